//! The live view cannot hurt the loop (tracker issue 31, item 4): hostile local clients on
//! loopback — 50 that subscribe and never read, 50 that read, 20 that send garbage and 10 that
//! each send one 63 MiB message — while a paced loop writes steps. The loop's p99 step time stays
//! within 2× of the same loop without clients, the process grows by at most 20 MB, at most
//! `DEFAULT_MAX_CLIENTS` clients are served at once, 300 half-open handshakes make no threads
//! beyond the cap and are dropped after `HANDSHAKE_TIMEOUT`, and after the recording is finished
//! every server thread has ended (threads counted from /proc/self/task).
//!
//! One test function in its own binary: the thread count of the process is the test's alone.
//! Run with `--features live`.

#![cfg(all(feature = "live", target_os = "linux"))]
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing, clippy::panic)]

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Barrier};
use std::time::{Duration, Instant};

use exo_core::SVector;
use exo_mcap::live::{LiveServer, DEFAULT_MAX_CLIENTS, HANDSHAKE_TIMEOUT, SUBPROTOCOL};
use exo_mcap::Recorder;
use exo_sim::Step;
use serde_json::{json, Value};
use tungstenite::client::IntoClientRequest;
use tungstenite::http::HeaderValue;
use tungstenite::protocol::WebSocketConfig;
use tungstenite::{Message, WebSocket};

/// Threads of this process.
fn threads() -> usize {
    std::fs::read_dir("/proc/self/task").unwrap().count()
}

/// Threads of this process named as the live server's (`exo-live-accept`, `exo-live-client`).
fn live_threads() -> usize {
    std::fs::read_dir("/proc/self/task")
        .unwrap()
        .filter_map(|t| std::fs::read_to_string(t.ok()?.path().join("comm")).ok())
        .filter(|name| name.starts_with("exo-live"))
        .count()
}

/// Resident set size of this process, MB.
fn rss_mb() -> f64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap();
    let line = status.lines().find(|l| l.starts_with("VmRSS:")).unwrap();
    line.split_whitespace().nth(1).unwrap().parse::<f64>().unwrap() / 1024.0
}

fn step(k: usize) -> Step<4> {
    let mut s = Step { t: k as f64 * 1e-3, ..Step::default() };
    let x = 0.001 * k as f64;
    s.values[0] = Some(SVector::<f64, 4>::new(x.sin(), x.cos(), 0.5, -0.5));
    s.values[1] = Some(SVector::<f64, 4>::new(x.cos(), -x.sin(), 0.0, 0.0));
    s.values[2] = Some(SVector::repeat(0.25));
    s
}

/// A paced loop: `steps` steps every `period`, each a little arithmetic (the controller's
/// stand-in) and a `write_step`; returns the p99 of the step times, µs.
fn run_loop(rec: &mut Recorder<4>, k0: usize, steps: usize, period: Duration) -> f64 {
    let mut times = Vec::with_capacity(steps);
    let start = Instant::now();
    for k in 0..steps {
        let due = start + period * k as u32;
        while Instant::now() < due {
            std::thread::sleep(Duration::from_micros(50));
        }
        let t0 = Instant::now();
        let mut s = step(k0 + k);
        let mut acc = 0.0;
        for j in 0..200 {
            acc += (j as f64 * 1e-3 + s.t).sin();
        }
        s.values[2] = Some(SVector::repeat(acc * 1e-3));
        rec.write_step(&s).unwrap();
        times.push(t0.elapsed().as_secs_f64() * 1e6);
    }
    times.sort_by(f64::total_cmp);
    times[(times.len() * 99) / 100]
}

/// A WebSocket client of the live view with small buffers (its memory is this process's too);
/// None when the server refuses it (over the cap).
fn connect(addr: SocketAddr) -> Option<WebSocket<TcpStream>> {
    let stream = TcpStream::connect(addr).ok()?;
    stream.set_read_timeout(Some(Duration::from_secs(3))).ok()?;
    let mut req = format!("ws://{addr}").into_client_request().unwrap();
    req.headers_mut().insert("Sec-WebSocket-Protocol", HeaderValue::from_static(SUBPROTOCOL));
    let config = WebSocketConfig::default().read_buffer_size(4096).write_buffer_size(0);
    tungstenite::client::client_with_config(req, stream, Some(config)).ok().map(|(ws, _)| ws)
}

/// Reads until every advertised channel is known and subscribes to all of them.
fn subscribe_all(ws: &mut WebSocket<TcpStream>) -> Option<()> {
    let mut ids = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(2);
    while ids.len() < 3 && Instant::now() < deadline {
        if let Message::Text(t) = ws.read().ok()? {
            let v: Value = serde_json::from_str(t.as_str()).ok()?;
            if v["op"] == "advertise" {
                ids.extend(v["channels"].as_array()?.iter().filter_map(|c| c["id"].as_u64()));
            }
        }
    }
    let subs: Vec<Value> =
        ids.iter().enumerate().map(|(i, c)| json!({"id": i as u64 + 1, "channelId": c})).collect();
    ws.send(Message::text(json!({"op": "subscribe", "subscriptions": subs}).to_string())).ok()
}

/// Tries to do `f` until it succeeds once or `stop` (every 100 ms: a refused client comes back).
fn retrying(stop: &AtomicBool, mut f: impl FnMut() -> bool) {
    while !stop.load(Ordering::Relaxed) && !f() {
        std::thread::sleep(Duration::from_millis(100));
    }
}

#[test]
fn hostile_local_clients_do_not_hurt_the_loop_and_every_thread_ends() {
    let baseline_threads = threads();
    let server = LiveServer::start(0).unwrap();
    let addr = server.addr();
    assert!(addr.ip().is_loopback());
    let dir = std::env::temp_dir().join(format!("exo-mcap-live-limits-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("limits.mcap");
    let mut rec = Recorder::<4>::create(
        p.to_str().unwrap(),
        vec!["A".into(), "B".into(), "C".into(), "D".into()],
        None,
        Vec::new(),
    )
    .unwrap();
    rec.set_live(Arc::clone(&server)).unwrap();
    let period = Duration::from_micros(500);

    // Warm-up (the channels exist, the writer thread runs), then the loop without clients.
    let mut k = 0;
    run_loop(&mut rec, k, 200, period);
    k += 200;
    let steps = 2000;
    let quiet = run_loop(&mut rec, k, steps, period);
    k += steps;
    let rss_before = rss_mb();

    // The hostile clients, all at once, while the loop runs.
    let stop = Arc::new(AtomicBool::new(false));
    let received = Arc::new(AtomicUsize::new(0));
    let start = Arc::new(Barrier::new(131));
    let mut clients = Vec::new();
    for i in 0..130 {
        let (stop, received, start) = (Arc::clone(&stop), Arc::clone(&received), Arc::clone(&start));
        clients.push(std::thread::spawn(move || {
            start.wait();
            match i {
                // Subscribe to everything, never read.
                0..50 => retrying(&stop, || {
                    let Some(mut ws) = connect(addr) else { return false };
                    if subscribe_all(&mut ws).is_none() {
                        return false;
                    }
                    while !stop.load(Ordering::Relaxed) {
                        std::thread::sleep(Duration::from_millis(20));
                    }
                    true
                }),
                // Subscribe and read everything.
                50..100 => retrying(&stop, || {
                    let Some(mut ws) = connect(addr) else { return false };
                    if subscribe_all(&mut ws).is_none() {
                        return false;
                    }
                    while !stop.load(Ordering::Relaxed) {
                        match ws.read() {
                            Ok(Message::Binary(_)) => {
                                received.fetch_add(1, Ordering::Relaxed);
                            }
                            Ok(_) => {}
                            Err(_) => return false,
                        }
                    }
                    true
                }),
                // Garbage: half before any handshake, half as WebSocket frames after it.
                100..120 => retrying(&stop, || {
                    let mut x: u64 = 0x9e37_79b9_7f4a_7c15 ^ i as u64;
                    let mut garbage = [0u8; 4096];
                    for b in garbage.iter_mut() {
                        x ^= x << 13;
                        x ^= x >> 7;
                        x ^= x << 17;
                        *b = x as u8;
                    }
                    let stream = if i % 2 == 0 {
                        TcpStream::connect(addr).ok()
                    } else {
                        connect(addr).map(WebSocket::into_inner)
                    };
                    let Some(mut stream) = stream else { return false };
                    for _ in 0..64 {
                        if stream.write_all(&garbage).is_err() {
                            break;
                        }
                    }
                    false
                }),
                // One 63 MiB binary message each, streamed from a small buffer.
                _ => retrying(&stop, || {
                    let Some(ws) = connect(addr) else { return false };
                    let mut stream = ws.into_inner();
                    let len: u64 = 63 << 20;
                    let mut header = vec![0x82, 0xFF];
                    header.extend_from_slice(&len.to_be_bytes());
                    header.extend_from_slice(&[1, 2, 3, 4]);
                    if stream.write_all(&header).is_err() {
                        return false;
                    }
                    let chunk = [0u8; 65536];
                    let mut sent = 0u64;
                    while sent < len && stream.write_all(&chunk).is_ok() {
                        sent += chunk.len() as u64;
                    }
                    // Refused before the message is read: the server closed the connection.
                    let mut buf = [0u8; 64];
                    let _ = stream.set_read_timeout(Some(Duration::from_millis(200)));
                    let _ = stream.read(&mut buf);
                    sent < len
                }),
            }
        }));
    }
    start.wait();
    // Let the clients connect and fill their queues, then the measured loop.
    let watch_stop = Arc::new(AtomicBool::new(false));
    let watch = {
        let (server, watch_stop) = (Arc::clone(&server), Arc::clone(&watch_stop));
        std::thread::spawn(move || {
            let (mut most_clients, mut most_rss) = (0, 0.0f64);
            while !watch_stop.load(Ordering::Relaxed) {
                most_clients = most_clients.max(server.clients());
                most_rss = most_rss.max(rss_mb());
                std::thread::sleep(Duration::from_millis(20));
            }
            (most_clients, most_rss)
        })
    };
    run_loop(&mut rec, k, 600, period);
    k += 600;
    let loaded = run_loop(&mut rec, k, steps, period);
    k += steps;
    stop.store(true, Ordering::Relaxed);
    for c in clients {
        c.join().unwrap();
    }
    watch_stop.store(true, Ordering::Relaxed);
    let (most_clients, most_rss) = watch.join().unwrap();
    eprintln!(
        "p99 step: {quiet:.1} µs without clients, {loaded:.1} µs with them; RSS {rss_before:.1} → {most_rss:.1} MB; \
         {most_clients} clients at most; {} messages read",
        received.load(Ordering::Relaxed)
    );
    assert!(loaded <= 2.0 * quiet, "p99 step time {loaded:.1} µs with clients, {quiet:.1} µs without");
    assert!(most_rss - rss_before <= 20.0, "RSS grew from {rss_before:.1} to {most_rss:.1} MB");
    assert!(most_clients <= DEFAULT_MAX_CLIENTS, "{most_clients} clients at once");
    // Whether a reading client got one of the 8 places among 130 is a race (the count is
    // printed above); that the live view still serves readers is asserted after the attack.

    // 300 half-open handshakes: no thread beyond the cap, all dropped after the timeout, and a
    // real client is served afterwards.
    std::thread::sleep(Duration::from_millis(300)); // the hostile connections' threads end
    let served = threads();
    let half_open: Vec<TcpStream> = (0..300).filter_map(|_| TcpStream::connect(addr).ok()).collect();
    std::thread::sleep(Duration::from_millis(200));
    assert!(
        threads() <= served + DEFAULT_MAX_CLIENTS,
        "{} threads with 300 half-open connections, {served} before",
        threads()
    );
    std::thread::sleep(HANDSHAKE_TIMEOUT + Duration::from_millis(300));
    assert_eq!(server.clients(), 0);
    let mut ws = connect(addr).expect("served once the half-open connections timed out");
    assert!(matches!(ws.read().unwrap(), Message::Text(t) if t.as_str().contains("serverInfo")));
    // ... and gets the messages it subscribes to (reads time out after 3 s: no hang).
    subscribe_all(&mut ws).expect("subscribed after the attack");
    std::thread::sleep(Duration::from_millis(100));
    for _ in 0..20 {
        rec.write_step(&step(k)).unwrap();
        k += 1;
        std::thread::sleep(Duration::from_millis(2));
    }
    let got = (0..200).any(|_| matches!(ws.read(), Ok(Message::Binary(_))));
    assert!(got, "a client after the attack gets the messages it subscribed to");
    rec.write_step(&step(k)).unwrap();

    // Finishing the recording closes the server (the recorder holds the last reference).
    drop(server);
    rec.finish(Some(("ok", None, None))).unwrap();
    drop(half_open);
    drop(ws);
    assert_eq!(live_threads(), 0, "every live-view thread ended");
    assert!(threads() <= baseline_threads, "{} threads after close, {baseline_threads} before", threads());
    let _ = std::fs::remove_dir_all(&dir);
}
