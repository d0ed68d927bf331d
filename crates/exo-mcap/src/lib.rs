//! exo-mcap: recordings of exo runs as MCAP files (<https://mcap.dev>) for Foxglove.
//!
//! [`McapFile`] writes on the calling thread; [`Recorder`] is the handle a control loop uses
//! (a writer thread formats, compresses and writes); [`read`] reads a recording back, tolerant
//! of a truncated file. Topics and fields come from exo-sim's [`exo_sim::STEP_FIELDS`]; see
//! [`writer`] for the layout.

pub mod integrity;
#[cfg(feature = "live")]
pub mod live;
pub mod reader;
pub mod scene;
pub mod writer;

pub use reader::{read, read_bytes, Extra, Recording};
pub use scene::{Scene, DEFAULT_TF_PERIOD};
pub use writer::{
    is_no_space, topic_of, McapFile, Recorder, Topic, BATCH, EXTRA_TOPIC, FLUSH_PERIOD_NS, FORMAT,
    METADATA_NAME, NO_SPACE, QUEUE, STATUS_TOPIC, TOPICS,
};
