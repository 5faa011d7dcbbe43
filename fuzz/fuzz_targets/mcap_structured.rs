//! Structured mutations of a real sample log: the fuzz input is a plan (a window of the log's messages and
//! edits to them: flipped or cut payloads, moved times, dropped and repeated messages, arbitrary J1939 frames,
//! transport-protocol transfers with lost packets, a hostile identity), rewritten as a *valid* MCAP (correct
//! CRCs, so the edits reach the decoders instead of stopping at the checksum) and ingested.
#![no_main]

use std::collections::BTreeMap;
use std::io::Cursor;
use std::sync::OnceLock;

use libfuzzer_sys::arbitrary::{self, Arbitrary, Unstructured};
use libfuzzer_sys::fuzz_target;
use opcycle::formats::can::j1939::encode_bam;
use opcycle::mcapio::read::{Item, for_each};
use opcycle::mcapio::{IDENTITY_METADATA, ros2};
use opcycle::oc::CanFrame;

#[path = "common.rs"]
mod common;

const SAMPLE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../sample_logs/nordic-gravel/NG-R02/ng-r02-20240506.mcap");

#[derive(Clone)]
struct Msg {
    topic: String,
    schema: String,
    schema_encoding: String,
    encoding: String,
    log_time: u64,
    data: Vec<u8>,
}

struct Sample {
    msgs: Vec<Msg>,
    metadata: Vec<(String, BTreeMap<String, String>)>,
    /// Index of a CAN frame message (its channel is reused for inserted frames).
    can: usize,
}

fn sample() -> &'static Sample {
    static S: OnceLock<Sample> = OnceLock::new();
    S.get_or_init(|| {
        let mut msgs = Vec::new();
        let mut metadata = Vec::new();
        for_each(std::path::Path::new(SAMPLE), |item| -> Result<(), ()> {
            match item {
                Item::Message(m) => msgs.push(Msg {
                    topic: m.topic.into(),
                    schema: m.schema.into(),
                    schema_encoding: m.schema_encoding.into(),
                    encoding: m.encoding.into(),
                    log_time: m.log_time,
                    data: m.data.to_vec(),
                }),
                Item::Metadata { name, map } => metadata.push((name.to_string(), map.clone())),
            }
            Ok(())
        })
        .unwrap_or_else(|_| panic!("read {SAMPLE}"));
        let can = msgs.iter().position(|m| m.schema == ros2::CAN_FRAME).expect("a CAN frame in the sample");
        Sample { msgs, metadata, can }
    })
}

#[derive(Debug)]
enum Op {
    Flip { msg: u16, at: u16, xor: u8 },
    Truncate { msg: u16, len: u16 },
    Time { msg: u16, t: u64 },
    Shift { msg: u16, dt_ms: i32 },
    Drop { msg: u16 },
    Repeat { msg: u16 },
    Payload { msg: u16, data: Vec<u8> },
    Can { msg: u16, id: u32, extended: bool, len: u8, data: [u8; 8] },
    Bam { msg: u16, pgn: u32, source: u8, bytes: Vec<u8>, lose: u8, reverse: bool },
}

#[derive(Debug)]
struct Plan {
    start: u32,
    stride: u8,
    count: u16,
    ops: Vec<Op>,
    identity: Option<(String, String, String)>,
    chunked: bool,
}

// Written out (not derived) so that the build needs no proc-macro beyond what the main crate uses.
impl<'a> Arbitrary<'a> for Op {
    fn arbitrary(u: &mut Unstructured<'a>) -> arbitrary::Result<Self> {
        Ok(match u.int_in_range(0..=8u8)? {
            0 => Op::Flip { msg: u.arbitrary()?, at: u.arbitrary()?, xor: u.arbitrary()? },
            1 => Op::Truncate { msg: u.arbitrary()?, len: u.arbitrary()? },
            2 => Op::Time { msg: u.arbitrary()?, t: u.arbitrary()? },
            3 => Op::Shift { msg: u.arbitrary()?, dt_ms: u.arbitrary()? },
            4 => Op::Drop { msg: u.arbitrary()? },
            5 => Op::Repeat { msg: u.arbitrary()? },
            6 => Op::Payload { msg: u.arbitrary()?, data: u.arbitrary()? },
            7 => Op::Can { msg: u.arbitrary()?, id: u.arbitrary()?, extended: u.arbitrary()?, len: u.arbitrary()?, data: u.arbitrary()? },
            _ => Op::Bam {
                msg: u.arbitrary()?,
                pgn: u.arbitrary()?,
                source: u.arbitrary()?,
                bytes: u.arbitrary()?,
                lose: u.arbitrary()?,
                reverse: u.arbitrary()?,
            },
        })
    }
}

impl<'a> Arbitrary<'a> for Plan {
    fn arbitrary(u: &mut Unstructured<'a>) -> arbitrary::Result<Self> {
        Ok(Plan {
            start: u.arbitrary()?,
            stride: u.arbitrary()?,
            count: u.arbitrary()?,
            chunked: u.arbitrary()?,
            identity: u.arbitrary()?,
            ops: u.arbitrary_iter()?.take(64).collect::<arbitrary::Result<Vec<Op>>>()?,
        })
    }
}

fn apply(msgs: &mut Vec<Msg>, op: Op, can: &Msg) {
    if msgs.is_empty() {
        return;
    }
    let n = msgs.len();
    let at = |i: u16| usize::from(i) % n;
    match op {
        Op::Flip { msg, at: k, xor } => {
            let d = &mut msgs[at(msg)].data;
            if !d.is_empty() {
                let k = usize::from(k) % d.len();
                d[k] ^= xor;
            }
        }
        Op::Truncate { msg, len } => msgs[at(msg)].data.truncate(usize::from(len)),
        Op::Time { msg, t } => msgs[at(msg)].log_time = t,
        Op::Shift { msg, dt_ms } => {
            let m = &mut msgs[at(msg)];
            m.log_time = m.log_time.saturating_add_signed(i64::from(dt_ms) * 1_000_000);
        }
        Op::Drop { msg } => {
            msgs.remove(at(msg));
        }
        Op::Repeat { msg } => {
            let m = msgs[at(msg)].clone();
            msgs.insert(at(msg), m);
        }
        Op::Payload { msg, data } => msgs[at(msg)].data = data,
        Op::Can { msg, id, extended, len, data } => {
            let len = len % 9;
            let mut d = [0u8; 8];
            d[..usize::from(len)].copy_from_slice(&data[..usize::from(len)]);
            let id = if extended { id & 0x1FFF_FFFF } else { id & 0x7FF };
            let i = at(msg);
            let f = CanFrame { t_ns: msgs[i].log_time, id, extended, len, data: d };
            msgs.insert(i, Msg { log_time: f.t_ns, data: ros2::encode_can_frame(&f), ..can.clone() });
        }
        Op::Bam { msg, pgn, source, mut bytes, lose, reverse } => {
            bytes.truncate(1785);
            if bytes.is_empty() {
                bytes.push(b'*');
            }
            let i = at(msg);
            let mut frames = encode_bam(pgn & 0x3_FFFF, source, &bytes, msgs[i].log_time, 50_000_000);
            if lose > 0 && frames.len() > 1 {
                frames.remove(1 + usize::from(lose) % (frames.len() - 1));
            }
            if reverse {
                frames[1..].reverse();
            }
            for (k, f) in frames.iter().enumerate() {
                let m = Msg { log_time: f.t_ns, data: ros2::encode_can_frame(f), ..can.clone() };
                msgs.insert((i + k).min(msgs.len()), m);
            }
        }
    }
}

fn write(msgs: &[Msg], metadata: &[(String, BTreeMap<String, String>)], chunked: bool) -> Vec<u8> {
    let opts = mcap::WriteOptions::new().use_chunks(chunked).compression(None);
    let mut w = opts.create(Cursor::new(Vec::new())).expect("writer");
    let mut channels: BTreeMap<(String, String, String, String), u16> = BTreeMap::new();
    for (seq, m) in msgs.iter().enumerate() {
        let key = (m.topic.clone(), m.schema.clone(), m.schema_encoding.clone(), m.encoding.clone());
        let ch = match channels.get(&key) {
            Some(&c) => c,
            None => {
                let schema_id = if m.schema.is_empty() { 0 } else { w.add_schema(&m.schema, &m.schema_encoding, b"").expect("schema") };
                let c = w.add_channel(schema_id, &m.topic, &m.encoding, &BTreeMap::new()).expect("channel");
                channels.insert(key, c);
                c
            }
        };
        let header = mcap::records::MessageHeader { channel_id: ch, sequence: seq as u32, log_time: m.log_time, publish_time: m.log_time };
        w.write_to_known_channel(&header, &m.data).expect("message");
    }
    for (name, map) in metadata {
        w.write_metadata(&mcap::records::Metadata { name: name.clone(), metadata: map.clone() }).expect("metadata");
    }
    w.finish().expect("finish");
    w.into_inner().into_inner()
}

fuzz_target!(|plan: Plan| {
    let s = sample();
    let stride = 1 + usize::from(plan.stride % 64);
    let count = usize::from(plan.count).min(3000);
    let start = plan.start as usize % s.msgs.len();
    let mut msgs: Vec<Msg> = s.msgs.iter().skip(start).step_by(stride).take(count).cloned().collect();
    let can = s.msgs[s.can].clone();
    for op in plan.ops.into_iter().take(64) {
        apply(&mut msgs, op, &can);
    }
    let mut metadata = s.metadata.clone();
    if let Some((c, v, l)) = plan.identity {
        metadata.retain(|(n, _)| n != IDENTITY_METADATA);
        let map = BTreeMap::from([("customer".to_string(), c), ("vehicle".to_string(), v), ("log_id".to_string(), l)]);
        metadata.push((IDENTITY_METADATA.to_string(), map));
    }
    let bytes = write(&msgs, &metadata, plan.chunked);
    common::ingest_bytes(&bytes);
});
