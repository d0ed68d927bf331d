//! A live view: the recording's channels served over Foxglove's WebSocket protocol
//! (`foxglove.websocket.v1`, <https://github.com/foxglove/ws-protocol>) while the run goes on,
//! so Foxglove ("Open connection" → Foxglove WebSocket, `ws://127.0.0.1:8765`) shows it live.
//! Behind the cargo feature `live`.
//!
//! The server binds 127.0.0.1 only. On connection a client gets `serverInfo` and an `advertise`
//! of every channel (later channels are advertised as they are created); it sends `subscribe` /
//! `unsubscribe`; each message of a subscribed channel goes out as a binary frame
//! (opcode 0x01, subscription id u32, log time u64 ns, the JSON payload).
//!
//! Back-pressure: none on the run. Each client has a queue of [`CLIENT_QUEUE`] messages; a client
//! that falls that far behind misses messages (the file still has them all).

use std::collections::BTreeMap;
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender, TryRecvError};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Duration;

use serde_json::{json, Value};
use tungstenite::handshake::server::{ErrorResponse, Request, Response};
use tungstenite::http::HeaderValue;
use tungstenite::{Message, WebSocket};

/// The WebSocket subprotocol of Foxglove's protocol.
pub const SUBPROTOCOL: &str = "foxglove.websocket.v1";
/// The usual port of a Foxglove WebSocket server.
pub const DEFAULT_PORT: u16 = 8765;
/// Messages queued per client at most; a slower client misses messages.
pub const CLIENT_QUEUE: usize = 4096;

/// One advertised channel.
#[derive(Clone)]
struct Channel {
    id: u32,
    topic: String,
    schema_name: String,
    /// Message encoding (`protobuf`, `json`).
    encoding: String,
    /// Schema encoding (`protobuf`, `jsonschema`).
    schema_encoding: String,
    /// The schema as the protocol sends it: text for JSON schemas, base64 for binary ones.
    schema: String,
}

impl Channel {
    fn json(&self) -> Value {
        json!({
            "id": self.id,
            "topic": self.topic,
            "encoding": self.encoding,
            "schemaName": self.schema_name,
            "schema": self.schema,
            "schemaEncoding": self.schema_encoding,
        })
    }
}

enum Out {
    Text(String),
    Binary(Vec<u8>),
}

struct Client {
    tx: SyncSender<Out>,
    /// Channel id → subscription id.
    subs: Arc<Mutex<BTreeMap<u32, u32>>>,
}

#[derive(Default)]
struct Shared {
    channels: Vec<Channel>,
    clients: Vec<Client>,
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

/// A Foxglove WebSocket server on 127.0.0.1; stops accepting when dropped.
pub struct LiveServer {
    shared: Arc<Mutex<Shared>>,
    addr: SocketAddr,
    stop: Arc<AtomicBool>,
}

impl LiveServer {
    /// Serves on 127.0.0.1:`port` (0: any free port, see [`LiveServer::addr`]). An error names
    /// the port when it cannot be bound.
    pub fn start(port: u16) -> Result<Arc<Self>, String> {
        let listener = TcpListener::bind(("127.0.0.1", port))
            .map_err(|e| format!("live port: cannot listen on 127.0.0.1:{port}: {e}"))?;
        let addr = listener.local_addr().map_err(|e| format!("live port: {e}"))?;
        listener.set_nonblocking(true).map_err(|e| format!("live port: {e}"))?;
        let server = Arc::new(Self { shared: Arc::default(), addr, stop: Arc::new(AtomicBool::new(false)) });
        let shared = Arc::clone(&server.shared);
        let stop = Arc::clone(&server.stop);
        std::thread::Builder::new()
            .name("exo-live-accept".into())
            .spawn(move || {
                while !stop.load(Ordering::Relaxed) {
                    match listener.accept() {
                        Ok((stream, _)) => {
                            let shared = Arc::clone(&shared);
                            let stop = Arc::clone(&stop);
                            let _ = std::thread::Builder::new()
                                .name("exo-live-client".into())
                                .spawn(move || serve(stream, &shared, &stop));
                        }
                        Err(_) => std::thread::sleep(Duration::from_millis(10)),
                    }
                }
            })
            .map_err(|e| format!("live: cannot start the server thread: {e}"))?;
        Ok(server)
    }

    /// The address served.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// Advertises a channel (to the clients connected now and to later ones): its message
    /// encoding (`protobuf`, `json`), schema encoding (`protobuf`, `jsonschema`) and schema
    /// data (a protobuf `FileDescriptorSet` goes out in base64, as the protocol says).
    pub fn add_channel(
        &self,
        id: u32,
        topic: &str,
        schema_name: &str,
        encoding: &str,
        schema_encoding: &str,
        schema: &[u8],
    ) {
        let schema = if schema_encoding == "protobuf" {
            base64(schema)
        } else {
            String::from_utf8_lossy(schema).into_owned()
        };
        let ch = Channel {
            id,
            topic: topic.into(),
            schema_name: schema_name.into(),
            encoding: encoding.into(),
            schema_encoding: schema_encoding.into(),
            schema,
        };
        let msg = json!({"op": "advertise", "channels": [ch.json()]}).to_string();
        let mut s = lock(&self.shared);
        s.clients.retain(|c| {
            !matches!(
                c.tx.try_send(Out::Text(msg.clone())),
                Err(std::sync::mpsc::TrySendError::Disconnected(_))
            )
        });
        s.channels.push(ch);
    }

    /// Sends a message of channel `id` at log time `time_ns` to every client subscribed to it.
    pub fn publish(&self, id: u32, time_ns: u64, payload: &[u8]) {
        let mut s = lock(&self.shared);
        s.clients.retain(|c| {
            let Some(&sub) = lock(&c.subs).get(&id) else { return true };
            let mut frame = Vec::with_capacity(13 + payload.len());
            frame.push(0x01);
            frame.extend_from_slice(&sub.to_le_bytes());
            frame.extend_from_slice(&time_ns.to_le_bytes());
            frame.extend_from_slice(payload);
            !matches!(c.tx.try_send(Out::Binary(frame)), Err(std::sync::mpsc::TrySendError::Disconnected(_)))
        });
    }
}

impl Drop for LiveServer {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}

/// Accepts the handshake only with Foxglove's subprotocol, and answers with it.
fn handshake(req: &Request, mut resp: Response) -> Result<Response, ErrorResponse> {
    let offered = req
        .headers()
        .get_all("Sec-WebSocket-Protocol")
        .iter()
        .filter_map(|v| v.to_str().ok())
        .any(|v| v.split(',').any(|p| p.trim() == SUBPROTOCOL));
    if offered {
        resp.headers_mut().insert("Sec-WebSocket-Protocol", HeaderValue::from_static(SUBPROTOCOL));
    }
    Ok(resp)
}

/// One client: handshake, serverInfo and advertise, then its subscriptions and messages.
fn serve(stream: TcpStream, shared: &Mutex<Shared>, stop: &AtomicBool) {
    let _ = stream.set_nonblocking(false);
    let Ok(mut ws) = tungstenite::accept_hdr(stream, handshake) else { return };
    let _ = ws.get_ref().set_read_timeout(Some(Duration::from_millis(5)));
    let (tx, rx) = sync_channel::<Out>(CLIENT_QUEUE);
    let subs = Arc::new(Mutex::new(BTreeMap::new()));
    let channels: Vec<Value> = {
        let mut s = lock(shared);
        s.clients.push(Client { tx, subs: Arc::clone(&subs) });
        s.channels.iter().map(Channel::json).collect()
    };
    let info = json!({
        "op": "serverInfo",
        "name": "exo",
        "capabilities": [],
        "supportedEncodings": [],
        "metadata": {},
    });
    if ws.send(Message::text(info.to_string())).is_err()
        || ws.send(Message::text(json!({"op": "advertise", "channels": channels}).to_string())).is_err()
    {
        return;
    }
    while !stop.load(Ordering::Relaxed) {
        if !drain(&mut ws, &rx) {
            return;
        }
        match ws.read() {
            Ok(Message::Text(t)) => handle(t.as_str(), &subs),
            Ok(Message::Close(_)) => return,
            Ok(_) => {}
            Err(tungstenite::Error::Io(e))
                if matches!(e.kind(), std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut) => {}
            Err(_) => return,
        }
    }
}

/// Sends what is queued for the client; false when the connection is gone.
fn drain(ws: &mut WebSocket<TcpStream>, rx: &Receiver<Out>) -> bool {
    loop {
        let msg = match rx.try_recv() {
            Ok(Out::Text(t)) => Message::text(t),
            Ok(Out::Binary(b)) => Message::binary(b),
            Err(TryRecvError::Empty) => return ws.flush().is_ok(),
            Err(TryRecvError::Disconnected) => return false,
        };
        if ws.write(msg).is_err() {
            return false;
        }
    }
}

/// A client's `subscribe` or `unsubscribe`.
fn handle(text: &str, subs: &Mutex<BTreeMap<u32, u32>>) {
    let Ok(v) = serde_json::from_str::<Value>(text) else { return };
    let id = |x: &Value, k: &str| x.get(k).and_then(Value::as_u64).and_then(|n| u32::try_from(n).ok());
    match v.get("op").and_then(Value::as_str) {
        Some("subscribe") => {
            let mut s = lock(subs);
            for sub in v.get("subscriptions").and_then(Value::as_array).into_iter().flatten() {
                if let (Some(sid), Some(cid)) = (id(sub, "id"), id(sub, "channelId")) {
                    s.insert(cid, sid);
                }
            }
        }
        Some("unsubscribe") => {
            let gone: Vec<u32> = v
                .get("subscriptionIds")
                .and_then(Value::as_array)
                .into_iter()
                .flatten()
                .filter_map(|x| x.as_u64().and_then(|n| u32::try_from(n).ok()))
                .collect();
            lock(subs).retain(|_, sid| !gone.contains(sid));
        }
        _ => {}
    }
}

/// Standard base64 (RFC 4648, with padding) of `data`.
pub fn base64(data: &[u8]) -> String {
    const ABC: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(data.len().div_ceil(3) * 4);
    for c in data.chunks(3) {
        let b =
            [c.first().copied().unwrap_or(0), c.get(1).copied().unwrap_or(0), c.get(2).copied().unwrap_or(0)];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..4 {
            if k <= c.len() {
                out.push(char::from(ABC.get(((n >> (18 - 6 * k)) & 63) as usize).copied().unwrap_or(b'A')));
            } else {
                out.push('=');
            }
        }
    }
    out
}
