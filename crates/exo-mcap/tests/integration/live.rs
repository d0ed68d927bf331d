//! The live view (tracker issue 15, item 4): a real WebSocket client on loopback speaks
//! Foxglove's protocol to the recorder's server, subscribes to `/exo/joint_state` and decodes a
//! joint-state message. Run with `--features live`.

#![cfg(feature = "live")]
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing, clippy::panic)]

use std::time::{Duration, Instant};

use exo_core::SVector;
use exo_mcap::live::{LiveServer, SUBPROTOCOL};
use exo_mcap::proto::{Decoder, Value as ProtoValue};
use exo_mcap::{read, Recorder};
use exo_sim::Step;
use serde_json::{json, Value};
use tungstenite::client::IntoClientRequest;
use tungstenite::http::HeaderValue;
use tungstenite::Message;

fn step(k: usize) -> Step<2> {
    let mut s = Step { t: k as f64 * 1e-3, ..Step::default() };
    s.values[0] = Some(SVector::<f64, 2>::new(0.001 * k as f64, -0.5));
    s.values[1] = Some(SVector::zeros());
    s
}

#[test]
fn a_loopback_client_subscribes_and_decodes_joint_states() {
    let server = LiveServer::start(0).unwrap();
    let addr = server.addr();
    assert!(addr.ip().is_loopback());
    let dir = std::env::temp_dir().join(format!("exo-mcap-live-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("live.mcap");
    let p = p.to_str().unwrap().to_string();
    let mut rec = Recorder::<2>::create(&p, vec!["A".into(), "B".into()], None, Vec::new()).unwrap();
    rec.set_live(server).unwrap();
    rec.set_epoch_ns(0).unwrap();
    // The run: a step every 0.2 ms of wall time (5x real time), until the client has its message.
    let done = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let run_done = std::sync::Arc::clone(&done);
    let run = std::thread::spawn(move || {
        let mut k = 0;
        let start = Instant::now();
        while !run_done.load(std::sync::atomic::Ordering::Relaxed)
            && start.elapsed() < Duration::from_secs(20)
        {
            rec.write_step(&step(k)).unwrap();
            k += 1;
            std::thread::sleep(Duration::from_micros(200));
        }
        rec.finish(Some(("ok", None, None))).unwrap();
        k
    });

    let mut req = format!("ws://{addr}").into_client_request().unwrap();
    req.headers_mut().insert("Sec-WebSocket-Protocol", HeaderValue::from_static(SUBPROTOCOL));
    let (mut ws, resp) = tungstenite::connect(req).unwrap();
    assert_eq!(resp.headers().get("Sec-WebSocket-Protocol").unwrap(), SUBPROTOCOL);
    let text = |m: Message| -> Value { serde_json::from_str(m.to_text().unwrap()).unwrap() };
    let info = text(ws.read().unwrap());
    assert_eq!(info["op"], "serverInfo");
    // Advertisements until /exo/joint_state is among them (channels appear at the first step).
    let mut channel = None;
    while channel.is_none() {
        let m = text(ws.read().unwrap());
        assert_eq!(m["op"], "advertise", "{m}");
        for c in m["channels"].as_array().unwrap() {
            if c["topic"] == "/exo/joint_state" {
                assert_eq!(c["encoding"], "protobuf");
                assert_eq!(c["schemaEncoding"], "protobuf");
                assert_eq!(c["schemaName"], "exo.JointState");
                let schema = unbase64(c["schema"].as_str().unwrap());
                let names = ["A".to_string(), "B".to_string()];
                let decoder = Decoder::new("exo.JointState", &schema, &names).unwrap();
                channel = Some((c["id"].as_u64().unwrap(), decoder));
            }
        }
    }
    let (channel, decoder) = channel.unwrap();
    ws.send(Message::text(
        json!({"op": "subscribe", "subscriptions": [{"id": 7, "channelId": channel}]}).to_string(),
    ))
    .unwrap();
    let mut got = Vec::new();
    while got.len() < 3 {
        match ws.read().unwrap() {
            Message::Binary(b) => {
                assert_eq!(b[0], 0x01, "message data opcode");
                assert_eq!(u32::from_le_bytes(b[1..5].try_into().unwrap()), 7, "our subscription");
                let time = u64::from_le_bytes(b[5..13].try_into().unwrap());
                let fields = decoder.decode(&b[13..]).unwrap();
                assert_eq!(fields[0].0, "t");
                let ProtoValue::Number(t) = fields[0].1 else { panic!("t: {fields:?}") };
                assert_eq!(time, (t * 1e9).round() as u64, "log time = t with epoch 0");
                let k = (t * 1e3).round() as usize;
                assert_eq!(fields[1].0, "q");
                assert_eq!(
                    fields[1].1,
                    ProtoValue::Joints(vec![(0, step(k).values[0].unwrap()[0]), (1, -0.5)])
                );
                got.push(k);
            }
            Message::Text(_) => {} // later advertisements
            other => panic!("unexpected {other:?}"),
        }
    }
    assert!(got.windows(2).all(|w| w[1] > w[0]), "in order: {got:?}");
    done.store(true, std::sync::atomic::Ordering::Relaxed);
    let steps = run.join().unwrap();
    // The file has every step, live view or not.
    assert_eq!(read(&p).unwrap().steps, steps);
}

/// Standard base64 back to bytes (the protocol's encoding of a binary schema).
fn unbase64(s: &str) -> Vec<u8> {
    const ABC: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut bits = 0u32;
    let mut n = 0;
    let mut out = Vec::new();
    for c in s.bytes().filter(|&c| c != b'=') {
        bits = (bits << 6) | ABC.iter().position(|&a| a == c).unwrap() as u32;
        n += 6;
        if n >= 8 {
            n -= 8;
            out.push((bits >> n) as u8);
        }
    }
    out
}

#[test]
fn base64_round_trips() {
    for data in [&b""[..], b"f", b"fo", b"foo", b"foob", &[0u8, 255, 17, 128, 3][..]] {
        assert_eq!(unbase64(&exo_mcap::live::base64(data)), data);
    }
    assert_eq!(exo_mcap::live::base64(b"foob"), "Zm9vYg==");
}

#[test]
fn the_client_cap_is_configurable_and_refuses_the_next_client() {
    assert!(LiveServer::start_with(0, 0).is_err());
    let too_many = LiveServer::start_with(0, exo_mcap::live::MAX_CLIENTS_LIMIT + 1).err().unwrap();
    assert!(too_many.contains("live_clients"), "{too_many}");
    let server = LiveServer::start_with(0, 2).unwrap();
    assert_eq!(server.max_clients(), 2);
    let addr = server.addr();
    let open = || {
        let mut req = format!("ws://{addr}").into_client_request().unwrap();
        req.headers_mut().insert("Sec-WebSocket-Protocol", HeaderValue::from_static(SUBPROTOCOL));
        tungstenite::connect(req)
    };
    let (mut a, _) = open().unwrap();
    let (mut b, _) = open().unwrap();
    for ws in [&mut a, &mut b] {
        assert!(matches!(ws.read().unwrap(), Message::Text(t) if t.as_str().contains("serverInfo")));
    }
    assert_eq!(server.clients(), 2);
    assert!(open().is_err(), "a third client is refused");
    // One leaves: the next one is served.
    drop(a);
    let start = Instant::now();
    let mut c = loop {
        match open() {
            Ok((ws, _)) => break ws,
            Err(_) if start.elapsed() < Duration::from_secs(5) => {
                std::thread::sleep(Duration::from_millis(20))
            }
            Err(e) => panic!("not served after a client left: {e}"),
        }
    };
    assert!(matches!(c.read().unwrap(), Message::Text(t) if t.as_str().contains("serverInfo")));
    server.close();
    assert_eq!(server.clients(), 0);
}
