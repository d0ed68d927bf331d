//! exo-mcap: recordings of exo runs as MCAP files (<https://mcap.dev>) for Foxglove.
//!
//! [`McapFile`] writes on the calling thread; [`Recorder`] is the handle a control loop uses
//! (a writer thread formats, compresses and writes, behind a bounded queue); [`read`] reads a
//! recording back through the checked parse of [`integrity`] (CRCs verified, lengths capped, an
//! unfinished chunk recovered). Topics and fields come from exo-sim's [`exo_sim::STEP_FIELDS`];
//! see [`writer`] for the layout, [`scene`] for the arm in 3D and, with the feature `live`,
//! `live` for the Foxglove WebSocket server.

pub mod any;
mod choice;
pub mod integrity;
#[cfg(feature = "live")]
pub mod live;
pub mod precision;
pub mod proto;
pub mod reader;
mod run;
pub mod scene;
pub mod writer;

pub use precision::Precision;
pub use reader::{read, read_bytes, Extra, Recording};
pub use run::{record_run, RecordedRun};
pub use scene::{Scene, DEFAULT_TF_PERIOD};
pub use writer::{
    is_no_space, topic_of, Encoding, McapFile, Recorder, Topic, BATCH, EXTRA_TOPIC, FLUSH_PERIOD_NS, FORMAT,
    METADATA_NAME, NO_SPACE, QUEUE, STATUS_TOPIC, TOPICS,
};
