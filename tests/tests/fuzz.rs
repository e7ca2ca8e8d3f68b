//! Mutation fuzzing of what the project reads from outside: run records, TOML configurations
//! and the run announcement agents and monitors decode. Every case must be read or refused
//! without a panic, and the readers must never allocate more than a few times what they were
//! given, whatever lengths a forged frame claims (frames with valid checksums, so the decoder
//! itself is exercised). The fixed-size wire samples (poses, dones, control requests) are fuzzed
//! against live processes by the `forger` fixture's `--noise` (see `processes.rs`).

// A counting allocator needs `unsafe impl GlobalAlloc`; see the SAFETY comment below.
#![allow(unsafe_code)]
#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test
#![allow(clippy::cast_possible_truncation)] // the fuzzer's numbers are small by construction

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use swarm_common::model::id::RobotId;
use swarm_common::run::config::Config;
use swarm_common::run::record::{Frame, MAGIC, Record, RobotRecord, VERSION, encode};

/// The system allocator, noting the largest single allocation since the last reset.
struct Counting;

static LARGEST: AtomicUsize = AtomicUsize::new(0);

// SAFETY: every call is forwarded unchanged to the system allocator, which upholds the
// `GlobalAlloc` contract; the only addition is an atomic maximum of the requested size.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        LARGEST.fetch_max(layout.size(), Ordering::Relaxed);
        // SAFETY: the caller's layout is passed on as it came.
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `System.alloc` with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        LARGEST.fetch_max(new_size, Ordering::Relaxed);
        // SAFETY: forwarded unchanged.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// A small xorshift, so the cases are the same on every run.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

fn payloads() -> Vec<Vec<u8>> {
    let mut cfg = swarm_common::run::preset::by_name("flock-2d").unwrap();
    cfg.steps = 3;
    let mut frames = vec![Frame::Header {
        version: VERSION,
        config_toml: cfg.to_toml(),
        backend: "in-process".into(),
    }];
    for step in 0..3 {
        frames.push(Frame::Step {
            step,
            robots: (0..4)
                .map(|i| RobotRecord {
                    id: RobotId::from_index(i),
                    x: i as f64,
                    y: -1.5 * step as f64,
                    theta: 0.25,
                    behaviour: 2,
                })
                .collect(),
        });
    }
    frames.push(Frame::Event {
        tick: 1,
        id: RobotId::FIRST,
        kind: "died".into(),
        detail: "process 7 gone".into(),
    });
    frames.push(Frame::End {
        steps: 3,
        trajectory_digest: "0123456789abcdef".into(),
    });
    frames.iter().map(|f| encode(f)[8..].to_vec()).collect()
}

/// A record of `payloads`, each framed with its length and a valid checksum.
fn frame_all(payloads: &[Vec<u8>]) -> Vec<u8> {
    let mut out = MAGIC.to_vec();
    for p in payloads {
        out.extend_from_slice(&u32::try_from(p.len()).unwrap().to_le_bytes());
        out.extend_from_slice(&crc32fast::hash(p).to_le_bytes());
        out.extend_from_slice(p);
    }
    out
}

fn mutate(rng: &mut Rng, base: &[Vec<u8>]) -> Vec<u8> {
    let mut ps = base.to_vec();
    let victim = rng.below(ps.len());
    let p = &mut ps[victim];
    match rng.below(5) {
        // Flipped bytes, checksum recomputed.
        0 => {
            for _ in 0..=rng.below(4) {
                let at = rng.below(p.len());
                p[at] ^= 1 << rng.below(8);
            }
        }
        // A forged length: bincode's varint markers for a u32 or u64 that follow.
        1 => {
            let at = rng.below(p.len());
            let forged: &[u8] = if rng.below(2) == 0 {
                &[252, 0xff, 0xff, 0xff, 0x7f]
            } else {
                &[253, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0x0f]
            };
            p.splice(at..at, forged.iter().copied());
        }
        // A byte set to anything.
        2 => {
            let at = rng.below(p.len());
            p[at] = (rng.next() & 0xff) as u8;
        }
        // Truncated payload.
        3 => {
            let keep = rng.below(p.len());
            p.truncate(keep);
        }
        // Random junk appended.
        _ => {
            for _ in 0..=rng.below(16) {
                p.push((rng.next() & 0xff) as u8);
            }
        }
    }
    let mut bytes = frame_all(&ps);
    if rng.below(8) == 0 {
        // And sometimes a cut tail or a flipped length field on top.
        let cut = MAGIC.len() + rng.below(bytes.len() - MAGIC.len());
        bytes.truncate(cut);
    }
    bytes
}

#[test]
fn issue_11_no_mutated_record_panics_or_allocates_far_beyond_its_size() {
    let base = payloads();
    assert!(
        Record::decode(&frame_all(&base))
            .unwrap()
            .validate()
            .is_ok()
    );
    let mut rng = Rng(0x2545_f491_4f6c_dd1d);
    let mut read_back = 0usize;
    for case in 0..100_000 {
        let bytes = mutate(&mut rng, &base);
        LARGEST.store(0, Ordering::Relaxed);
        let rec = Record::decode(&bytes);
        if let Ok(r) = &rec {
            let _ = r.validate();
            let _ = r.digest();
            let _ = r.ending();
            read_back += r.frame_count();
        }
        let largest = LARGEST.load(Ordering::Relaxed);
        assert!(
            largest <= 8 * bytes.len() + 64 * 1024,
            "case {case}: {} input bytes made the reader allocate {largest} bytes at once",
            bytes.len()
        );
    }
    assert!(
        read_back > 100_000,
        "the cases were refused too early to test the decoder"
    );
}

#[test]
fn issue_11_the_two_forged_records_of_the_report_are_refused() {
    // One frame whose only string claims 2^40 bytes, and one claiming 2^64 − 1, both with a
    // valid checksum: refused as undecodable, never an abort.
    for claim in [
        [253, 0, 0, 0, 0, 0, 1, 0, 0],
        [253, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff],
    ] {
        // Variant 0 (Header), version 1, then the string length.
        let mut payload = vec![0u8, 1];
        payload.extend_from_slice(&claim);
        payload.extend_from_slice(b"abc");
        let bytes = frame_all(&[payload]);
        LARGEST.store(0, Ordering::Relaxed);
        let rec = Record::decode(&bytes).unwrap();
        assert_eq!(rec.frame_count(), 0);
        assert!(rec.stop.unwrap().reason.contains("undecodable"));
        assert!(LARGEST.load(Ordering::Relaxed) < 64 * 1024);
    }
}

#[test]
fn issue_11_no_mutated_configuration_panics() {
    let text = swarm_common::run::preset::by_name("flock-2c")
        .unwrap()
        .to_toml();
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let bytes = text.as_bytes();
    let mut accepted = 0;
    for _ in 0..20_000 {
        let mut b = bytes.to_vec();
        for _ in 0..=rng.below(3) {
            let at = rng.below(b.len());
            match rng.below(3) {
                0 => b[at] = (rng.next() & 0x7f) as u8,
                1 => {
                    b.remove(at);
                }
                _ => b.insert(at, b"0123456789.e-+=[]\n\"x"[rng.below(20)]),
            }
        }
        let Ok(t) = String::from_utf8(b) else {
            continue;
        };
        if let Ok(cfg) = Config::from_toml(&t, "fuzz")
            && cfg.validate().is_ok()
        {
            accepted += 1;
        }
    }
    assert!(
        accepted > 100,
        "only {accepted} mutated configurations were valid"
    );
}

#[test]
fn issue_11_no_mutated_announcement_panics_or_allocates_far_beyond_its_size() {
    use swarm_ipc::wire::{Announcement, Topology};
    let mut config = swarm_common::run::preset::by_name("flock-2c").unwrap();
    config.set_robot_count(12).unwrap();
    let bytes = Announcement {
        session: 0x1234_5678,
        world_pid: 4242,
        topology: Topology::Mesh,
        bounded: true,
        replay: false,
        config,
        resume: None,
        checkpoint_every: 0,
    }
    .to_bytes();
    assert!(Announcement::from_bytes(&bytes).is_ok());
    let mut rng = Rng(0x6a09_e667_f3bc_c909);
    let mut accepted = 0;
    for case in 0..100_000 {
        let mut b = bytes.clone();
        for _ in 0..=rng.below(4) {
            let at = rng.below(b.len());
            match rng.below(5) {
                0 => b[at] = (rng.next() & 0xff) as u8,
                1 => {
                    b.remove(at);
                }
                2 => b.insert(at, b"0123456789.e-+=[]{}\n\"x,#"[rng.below(24)]),
                3 => b.truncate(at),
                _ => {
                    let digits: Vec<u8> = (0..rng.below(40)).map(|_| b'9').collect();
                    b.splice(at..at, digits);
                }
            }
            if b.is_empty() {
                break;
            }
        }
        LARGEST.store(0, Ordering::Relaxed);
        if Announcement::from_bytes(&b).is_ok() {
            accepted += 1;
        }
        let largest = LARGEST.load(Ordering::Relaxed);
        assert!(
            largest <= 8 * b.len() + 64 * 1024,
            "case {case}: {} bytes made the decoder allocate {largest} bytes at once",
            b.len()
        );
    }
    assert!(
        accepted > 1000,
        "only {accepted} mutated announcements decoded: the cases were refused too early to test the checks"
    );
}
