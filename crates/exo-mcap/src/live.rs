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
//! # Threat model
//!
//! Any process of the machine can connect (loopback only, no authentication, no TLS): the live
//! view shows the run to whoever asks and takes nothing from them but subscriptions. What a
//! local client cannot do is hurt the run or the process:
//!
//! - **The run never waits for a client.** [`LiveServer::publish`] (on the recorder's writer
//!   thread, never the control loop) copies a message once, shares it between the clients and
//!   only `try_send`s it to each subscribed client's queue of [`CLIENT_QUEUE`] messages. A client
//!   whose queue is full gets no work at all (no frame, no lock) until its thread has sent the
//!   queue; it misses messages (the file still has them all).
//! - **Connections are capped**: at most `max_clients` ([`DEFAULT_MAX_CLIENTS`], at most
//!   [`MAX_CLIENTS_LIMIT`]) at once, counting those still in their handshake; a connection over
//!   the cap is closed at once, before any thread or buffer is made for it.
//! - **Timeouts**: a handshake not finished within [`HANDSHAKE_TIMEOUT`] and a client that does
//!   not take a write within [`WRITE_TIMEOUT`] are disconnected.
//! - **Messages from clients are capped** at [`MAX_CLIENT_MESSAGE`] bytes (frames and whole
//!   messages; tungstenite's `max_frame_size` / `max_message_size`): a longer one disconnects the
//!   client as soon as its header declares the length, before its bytes are read. A client
//!   holds at most [`MAX_SUBSCRIPTIONS`] subscriptions.
//! - **Every server thread ends** when the server is closed ([`LiveServer::close`], or dropped
//!   with the recording): the connections are shut down and the threads joined.

use std::collections::BTreeMap;
use std::io::ErrorKind;
use std::net::{Shutdown, SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender, TryRecvError, TrySendError};
use std::sync::{Arc, Mutex, PoisonError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use serde_json::{json, Value};
use tungstenite::handshake::server::{ErrorResponse, Request, Response, ServerHandshake};
use tungstenite::handshake::HandshakeError;
use tungstenite::http::HeaderValue;
use tungstenite::protocol::WebSocketConfig;
use tungstenite::{Message, WebSocket};

/// The WebSocket subprotocol of Foxglove's protocol.
pub const SUBPROTOCOL: &str = "foxglove.websocket.v1";
/// The usual port of a Foxglove WebSocket server.
pub const DEFAULT_PORT: u16 = 8765;
/// Messages queued per client at most; a slower client misses messages.
pub const CLIENT_QUEUE: usize = 1024;
/// Clients served at once by default (connections still in their handshake count).
pub const DEFAULT_MAX_CLIENTS: usize = 8;
/// The largest `max_clients` accepted: each client is a thread and a queue.
pub const MAX_CLIENTS_LIMIT: usize = 64;
/// The longest frame or message a client may send, bytes (its `subscribe` requests are far
/// shorter); a longer one disconnects it.
pub const MAX_CLIENT_MESSAGE: usize = 64 * 1024;
/// Subscriptions one client may hold at once.
pub const MAX_SUBSCRIPTIONS: usize = 256;
/// The time a client has to finish its WebSocket handshake.
pub const HANDSHAKE_TIMEOUT: Duration = Duration::from_secs(2);
/// The time a client has to take a write (its socket buffer full); then it is disconnected.
pub const WRITE_TIMEOUT: Duration = Duration::from_secs(1);
/// How often a client's thread looks at its queue and at the stop flag.
const POLL: Duration = Duration::from_millis(5);
/// How often the accept thread looks for connections and reaps finished client threads.
const ACCEPT_POLL: Duration = Duration::from_millis(10);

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

/// What a client's thread sends: text, or a message of a subscription (the payload shared by
/// every client that gets it).
enum Out {
    Text(Arc<str>),
    Data { sub: u32, time_ns: u64, payload: Arc<[u8]> },
}

/// A connected client as the publishing side sees it.
struct Client {
    /// Its connection number (the key of its stream in [`Shared::streams`]).
    conn: u64,
    tx: SyncSender<Out>,
    /// Set when its queue was found full; cleared by its thread once the queue is sent.
    full: Arc<AtomicBool>,
    /// Channel id → subscription id.
    subs: Arc<Mutex<BTreeMap<u32, u32>>>,
}

impl Client {
    /// Queues `out`; false when the client is gone (its thread ended).
    fn offer(&self, out: Out) -> bool {
        match self.tx.try_send(out) {
            Ok(()) => true,
            Err(TrySendError::Full(_)) => {
                self.full.store(true, Ordering::Relaxed);
                true
            }
            Err(TrySendError::Disconnected(_)) => false,
        }
    }
}

#[derive(Default)]
struct Shared {
    channels: Vec<Channel>,
    clients: Vec<Client>,
    /// A clone of every open connection (by connection number), shut down by `close`.
    streams: BTreeMap<u64, TcpStream>,
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

/// A Foxglove WebSocket server on 127.0.0.1; see the module documentation for its limits.
/// Closed by [`LiveServer::close`] or when dropped.
pub struct LiveServer {
    shared: Arc<Mutex<Shared>>,
    addr: SocketAddr,
    max_clients: usize,
    stop: Arc<AtomicBool>,
    accept: Mutex<Option<JoinHandle<()>>>,
}

impl LiveServer {
    /// Serves on 127.0.0.1:`port` (0: any free port, see [`LiveServer::addr`]) to at most
    /// [`DEFAULT_MAX_CLIENTS`] clients. An error names the port when it cannot be bound.
    pub fn start(port: u16) -> Result<Arc<Self>, String> {
        Self::start_with(port, DEFAULT_MAX_CLIENTS)
    }

    /// Serves on 127.0.0.1:`port` to at most `max_clients` clients at once (1 to
    /// [`MAX_CLIENTS_LIMIT`]; a connection over the cap is closed at once).
    pub fn start_with(port: u16, max_clients: usize) -> Result<Arc<Self>, String> {
        if !(1..=MAX_CLIENTS_LIMIT).contains(&max_clients) {
            return Err(format!(
                "live_clients: expected 1 to {MAX_CLIENTS_LIMIT} clients (MAX_CLIENTS_LIMIT), got {max_clients}"
            ));
        }
        let listener = TcpListener::bind(("127.0.0.1", port))
            .map_err(|e| format!("live port: cannot listen on 127.0.0.1:{port}: {e}"))?;
        let addr = listener.local_addr().map_err(|e| format!("live port: {e}"))?;
        listener.set_nonblocking(true).map_err(|e| format!("live port: {e}"))?;
        let shared: Arc<Mutex<Shared>> = Arc::default();
        let stop = Arc::new(AtomicBool::new(false));
        let accept = {
            let (shared, stop) = (Arc::clone(&shared), Arc::clone(&stop));
            std::thread::Builder::new()
                .name("exo-live-accept".into())
                .spawn(move || accept_loop(&listener, &shared, &stop, max_clients))
                .map_err(|e| format!("live: cannot start the server thread: {e}"))?
        };
        Ok(Arc::new(Self { shared, addr, max_clients, stop, accept: Mutex::new(Some(accept)) }))
    }

    /// The address served.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// The most clients served at once.
    pub fn max_clients(&self) -> usize {
        self.max_clients
    }

    /// Clients connected now (their handshake done).
    pub fn clients(&self) -> usize {
        lock(&self.shared).clients.len()
    }

    /// Stops serving: closes every connection and waits for every server thread to end
    /// (at most about [`ACCEPT_POLL`] plus a client's [`POLL`]). Idempotent; also done on drop.
    pub fn close(&self) {
        self.stop.store(true, Ordering::Relaxed);
        {
            let s = lock(&self.shared);
            for stream in s.streams.values() {
                let _ = stream.shutdown(Shutdown::Both);
            }
        }
        if let Some(accept) = lock(&self.accept).take() {
            let _ = accept.join();
        }
        let mut s = lock(&self.shared);
        s.clients.clear();
        s.streams.clear();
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
        let msg: Arc<str> = json!({"op": "advertise", "channels": [ch.json()]}).to_string().into();
        let mut s = lock(&self.shared);
        s.clients.retain(|c| c.offer(Out::Text(Arc::clone(&msg))));
        s.channels.push(ch);
    }

    /// Sends a message of channel `id` at log time `time_ns` to every client subscribed to it
    /// whose queue has room. Never waits for a client: the payload is copied once (only when
    /// some client takes it) and shared.
    pub fn publish(&self, id: u32, time_ns: u64, payload: &[u8]) {
        let mut s = lock(&self.shared);
        if s.clients.is_empty() {
            return;
        }
        let mut shared: Option<Arc<[u8]>> = None;
        s.clients.retain(|c| {
            if c.full.load(Ordering::Relaxed) {
                return true;
            }
            let Some(&sub) = lock(&c.subs).get(&id) else { return true };
            let payload = Arc::clone(shared.get_or_insert_with(|| Arc::from(payload)));
            c.offer(Out::Data { sub, time_ns, payload })
        });
    }
}

impl Drop for LiveServer {
    fn drop(&mut self) {
        self.close();
    }
}

/// The accept thread: a connection under the cap gets a thread, one over it is closed at once;
/// finished client threads are joined as they end, and all of them when stopping.
fn accept_loop(listener: &TcpListener, shared: &Arc<Mutex<Shared>>, stop: &Arc<AtomicBool>, max: usize) {
    let open = Arc::new(AtomicUsize::new(0));
    let mut threads: Vec<JoinHandle<()>> = Vec::new();
    let mut next: u64 = 0;
    while !stop.load(Ordering::Relaxed) {
        let (stream, _) = match listener.accept() {
            Ok(c) => c,
            Err(_) => {
                threads.retain(|t| !t.is_finished());
                std::thread::sleep(ACCEPT_POLL);
                continue;
            }
        };
        threads.retain(|t| !t.is_finished());
        if open.load(Ordering::Relaxed) >= max {
            let _ = stream.shutdown(Shutdown::Both);
            continue;
        }
        let Ok(clone) = stream.try_clone() else { continue };
        let conn = next;
        next += 1;
        lock(shared).streams.insert(conn, clone);
        if stop.load(Ordering::Relaxed) {
            // `close` may have shut the streams down before this one was added.
            let _ = stream.shutdown(Shutdown::Both);
        }
        open.fetch_add(1, Ordering::Relaxed);
        let (own_shared, own_stop, own_open) = (Arc::clone(shared), Arc::clone(stop), Arc::clone(&open));
        let spawned = std::thread::Builder::new().name("exo-live-client".into()).spawn(move || {
            serve(stream, conn, &own_shared, &own_stop);
            let mut s = lock(&own_shared);
            s.streams.remove(&conn);
            s.clients.retain(|c| c.conn != conn);
            drop(s);
            own_open.fetch_sub(1, Ordering::Relaxed);
        });
        match spawned {
            Ok(t) => threads.push(t),
            Err(_) => {
                if let Some(s) = lock(shared).streams.remove(&conn) {
                    let _ = s.shutdown(Shutdown::Both);
                }
                open.fetch_sub(1, Ordering::Relaxed);
            }
        }
    }
    for t in threads {
        let _ = t.join();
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

/// The WebSocket limits of a client connection: frames and messages capped at
/// [`MAX_CLIENT_MESSAGE`], small buffers.
fn ws_config() -> WebSocketConfig {
    WebSocketConfig::default()
        .read_buffer_size(8 * 1024)
        .write_buffer_size(64 * 1024)
        .max_write_buffer_size(4 << 20)
        .max_message_size(Some(MAX_CLIENT_MESSAGE))
        .max_frame_size(Some(MAX_CLIENT_MESSAGE))
}

/// The WebSocket handshake within [`HANDSHAKE_TIMEOUT`] (and until `stop`), else `None`.
fn accept_ws(stream: TcpStream, stop: &AtomicBool) -> Option<WebSocket<TcpStream>> {
    stream.set_nonblocking(false).ok()?;
    stream.set_read_timeout(Some(POLL * 4)).ok()?;
    stream.set_write_timeout(Some(WRITE_TIMEOUT)).ok()?;
    let _ = stream.set_nodelay(true);
    let start = Instant::now();
    let mut attempt = ServerHandshake::start(stream, handshake, Some(ws_config())).handshake();
    loop {
        match attempt {
            Ok(ws) => return Some(ws),
            Err(HandshakeError::Interrupted(mid)) => {
                if stop.load(Ordering::Relaxed) || start.elapsed() > HANDSHAKE_TIMEOUT {
                    return None;
                }
                attempt = mid.handshake();
            }
            Err(HandshakeError::Failure(_)) => return None,
        }
    }
}

/// One client: handshake, serverInfo and advertise, then its subscriptions and messages.
fn serve(stream: TcpStream, conn: u64, shared: &Mutex<Shared>, stop: &AtomicBool) {
    let Some(mut ws) = accept_ws(stream, stop) else { return };
    if ws.get_ref().set_read_timeout(Some(POLL)).is_err() {
        return;
    }
    let (tx, rx) = sync_channel::<Out>(CLIENT_QUEUE);
    let subs = Arc::new(Mutex::new(BTreeMap::new()));
    let full = Arc::new(AtomicBool::new(false));
    let channels: Vec<Value> = {
        let mut s = lock(shared);
        if stop.load(Ordering::Relaxed) {
            return;
        }
        s.clients.push(Client { conn, tx, full: Arc::clone(&full), subs: Arc::clone(&subs) });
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
        if !drain(&mut ws, &rx, &full) {
            return;
        }
        match ws.read() {
            Ok(Message::Text(t)) => handle(t.as_str(), &subs),
            Ok(Message::Close(_)) => return,
            Ok(_) => {}
            Err(tungstenite::Error::Io(e))
                if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {}
            Err(_) => return,
        }
    }
}

/// Sends what is queued for the client, then clears its `full` flag; false when the
/// connection is gone or the client did not take a write within [`WRITE_TIMEOUT`].
fn drain(ws: &mut WebSocket<TcpStream>, rx: &Receiver<Out>, full: &AtomicBool) -> bool {
    loop {
        let msg = match rx.try_recv() {
            Ok(Out::Text(t)) => Message::text(&*t),
            Ok(Out::Data { sub, time_ns, payload }) => {
                let mut frame = Vec::with_capacity(13 + payload.len());
                frame.push(0x01);
                frame.extend_from_slice(&sub.to_le_bytes());
                frame.extend_from_slice(&time_ns.to_le_bytes());
                frame.extend_from_slice(&payload);
                Message::binary(frame)
            }
            Err(TryRecvError::Empty) => {
                full.store(false, Ordering::Relaxed);
                return ws.flush().is_ok();
            }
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
                    if s.len() < MAX_SUBSCRIPTIONS || s.contains_key(&cid) {
                        s.insert(cid, sid);
                    }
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
