//! MT19937, seeded and drawn exactly as GNU Octave's `rand('twister', s)` and MATLAB's `rand`.
//!
//! The original programs draw their free-action steps from MATLAB's Mersenne Twister; Octave
//! seeds it with the reference `init_by_array` and makes each double from two 32-bit words
//! (`genrand_res53`). This is the same stream as `CPython`'s `random.seed(s); random.random()`,
//! which is how the check values in the tests were confirmed (docs/ORIGINAL.md §1).

use crate::model::id::RobotId;

const N: usize = 624;
const M: usize = 397;
const MATRIX_A: u32 = 0x9908_b0df;
const UPPER_MASK: u32 = 0x8000_0000;
const LOWER_MASK: u32 = 0x7fff_ffff;

/// Most words a checkpoint lets a generator be replayed over: a checkpoint keeps a stream as
/// its seed and the words drawn since, replayed when it is read, while that takes at most a few
/// milliseconds (2.5 ms for these 4 Mi words, release build); past it, as its 624 words.
pub const MAX_REPLAYED_WORDS: u64 = 1 << 22;

/// Longest seed key a checkpoint may name (the project's keys have at most 6 words).
const MAX_KEY_WORDS: usize = 16;

/// A 32-bit Mersenne Twister (MT19937) with the reference seeding routines.
#[derive(Clone, serde::Serialize, serde::Deserialize)]
#[serde(into = "SavedMt", try_from = "SavedMt")]
pub struct Mt19937 {
    state: [u32; N],
    index: usize,
    /// How it was seeded, while that is known (not after a checkpoint that kept the words).
    seeding: Option<Seeding>,
    /// Words drawn since it was seeded.
    drawn: u64,
}

/// How a generator was seeded.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
enum Seeding {
    /// `init_genrand(s)`.
    Word(u32),
    /// `init_by_array(key)`.
    Key(Vec<u32>),
}

/// A generator as a checkpoint keeps it: its seed and the words drawn since (about 40 bytes, to
/// be replayed), or, once that would be long to replay, its 624 words (2.5 KB, which were most
/// of a robot's checkpoint).
#[derive(serde::Serialize, serde::Deserialize)]
enum SavedMt {
    Replay { seeding: Seeding, drawn: u64 },
    State { state: Vec<u32>, index: usize },
}

impl From<Mt19937> for SavedMt {
    fn from(mt: Mt19937) -> Self {
        match mt.seeding {
            Some(seeding) if mt.drawn <= MAX_REPLAYED_WORDS => Self::Replay {
                seeding,
                drawn: mt.drawn,
            },
            _ => Self::State {
                state: mt.state.to_vec(),
                index: mt.index,
            },
        }
    }
}

impl TryFrom<SavedMt> for Mt19937 {
    type Error = String;

    fn try_from(saved: SavedMt) -> Result<Self, String> {
        match saved {
            SavedMt::Replay { seeding, drawn } => {
                // Input: a forged count must not hold the reader for hours.
                if drawn > MAX_REPLAYED_WORDS {
                    return Err(format!(
                        "a generator is to be replayed over {drawn} words, more than the {MAX_REPLAYED_WORDS} a checkpoint may ask for"
                    ));
                }
                let mut mt = match seeding {
                    Seeding::Word(w) => Self::from_u32(w),
                    Seeding::Key(key) if key.len() <= MAX_KEY_WORDS => Self::from_key(&key),
                    Seeding::Key(key) => {
                        return Err(format!(
                            "a generator's seed key has {} words, more than {MAX_KEY_WORDS}",
                            key.len()
                        ));
                    }
                };
                mt.skip(drawn);
                Ok(mt)
            }
            SavedMt::State { state, index } => {
                let len = state.len();
                let state: [u32; N] = state
                    .try_into()
                    .map_err(|_| format!("a generator's state has {len} words, not {N}"))?;
                if index > N {
                    return Err(format!("a generator's index {index} is past {N}"));
                }
                Ok(Self {
                    state,
                    index,
                    seeding: None,
                    drawn: 0,
                })
            }
        }
    }
}

impl std::fmt::Debug for Mt19937 {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Mt19937")
            .field("index", &self.index)
            .finish_non_exhaustive()
    }
}

impl Mt19937 {
    /// The reference `init_genrand(s)`.
    pub fn from_u32(seed: u32) -> Self {
        let mut state = [0u32; N];
        state[0] = seed;
        for i in 1..N {
            let prev = state[i - 1];
            state[i] = 1_812_433_253u32
                .wrapping_mul(prev ^ (prev >> 30))
                .wrapping_add(u32::try_from(i).expect("i < 624"));
        }
        Self {
            state,
            index: N,
            seeding: Some(Seeding::Word(seed)),
            drawn: 0,
        }
    }

    /// The reference `init_by_array(key)`; an empty key is treated as `[0]`.
    pub fn from_key(key: &[u32]) -> Self {
        let key: &[u32] = if key.is_empty() { &[0] } else { key };
        let mut mt = Self::from_u32(19_650_218);
        let s = &mut mt.state;
        let (mut i, mut j) = (1usize, 0usize);
        for _ in 0..N.max(key.len()) {
            let prev = s[i - 1];
            s[i] = (s[i] ^ (prev ^ (prev >> 30)).wrapping_mul(1_664_525))
                .wrapping_add(key[j])
                .wrapping_add(u32::try_from(j).expect("key index fits u32"));
            i += 1;
            j += 1;
            if i >= N {
                s[0] = s[N - 1];
                i = 1;
            }
            if j >= key.len() {
                j = 0;
            }
        }
        for _ in 0..N - 1 {
            let prev = s[i - 1];
            s[i] = (s[i] ^ (prev ^ (prev >> 30)).wrapping_mul(1_566_083_941))
                .wrapping_sub(u32::try_from(i).expect("i < 624"));
            i += 1;
            if i >= N {
                s[0] = s[N - 1];
                i = 1;
            }
        }
        s[0] = 0x8000_0000;
        mt.seeding = Some(Seeding::Key(key.to_vec()));
        mt
    }

    /// Octave's `rand('twister', seed)`: `init_by_array` over the seed's 32-bit words, low first
    /// (one word for seeds below 2^32, as Octave and `CPython` do).
    pub fn dissertation(seed: u64) -> Self {
        Self::from_key(&seed_words(seed))
    }

    /// The stream a robot owns in `per-robot` mode: derived from the run seed and the robot id
    /// only, so it is the same whichever process steps the robot.
    pub fn per_robot(seed: u64, robot: RobotId) -> Self {
        let robot_id = robot.get();
        let lo = (seed & 0xffff_ffff) as u32;
        let hi = (seed >> 32) as u32;
        // The tag keeps these keys disjoint from every key `dissertation` can produce.
        Self::from_key(&[lo, hi, robot_id, 0x5357_524d])
    }

    /// The stream of a robot's perception (`[sensing]`), from step `from`: apart from the
    /// model's stream, so noise and loss never shift a free-action draw.
    pub fn sensing(seed: u64, robot: RobotId, from: u64) -> Self {
        let lo = |v: u64| (v & 0xffff_ffff) as u32;
        let hi = |v: u64| (v >> 32) as u32;
        Self::from_key(&[
            lo(seed),
            hi(seed),
            robot.get(),
            0x5345_4e53,
            lo(from),
            hi(from),
        ])
    }

    /// The stream of a robot that rejoined the run at `tick`: it cannot continue its old
    /// stream (that state died with its process), so it takes one derived from the rejoin.
    pub fn per_robot_rejoined(seed: u64, robot: RobotId, tick: u64) -> Self {
        let robot_id = robot.get();
        let w = |v: u64, hi: bool| {
            if hi {
                (v >> 32) as u32
            } else {
                (v & 0xffff_ffff) as u32
            }
        };
        Self::from_key(&[
            w(seed, false),
            w(seed, true),
            robot_id,
            0x5257_4a4e,
            w(tick, false),
            w(tick, true),
        ])
    }

    fn twist(&mut self) {
        // The reference's three loops, without its `% N`: the words past N − M are made from
        // words this twist has already made, as there.
        let s = &mut self.state;
        let mix = |a: u32, b: u32, c: u32| {
            let y = (a & UPPER_MASK) | (b & LOWER_MASK);
            c ^ (y >> 1) ^ if y & 1 == 0 { 0 } else { MATRIX_A }
        };
        for i in 0..N - M {
            s[i] = mix(s[i], s[i + 1], s[i + M]);
        }
        for i in N - M..N - 1 {
            s[i] = mix(s[i], s[i + 1], s[i + M - N]);
        }
        s[N - 1] = mix(s[N - 1], s[0], s[M - 1]);
        self.index = 0;
    }

    /// Moves on by `words` words, as that many [`Self::next_u32`] would (the tempering does not
    /// touch the state, so only the twists are made).
    fn skip(&mut self, words: u64) {
        let mut left = words;
        while left > 0 {
            if self.index >= N {
                self.twist();
            }
            let room = (N - self.index) as u64;
            let take = left.min(room);
            self.index += usize::try_from(take).expect("at most 624");
            left -= take;
        }
        self.drawn += words;
    }

    /// The next tempered 32-bit word.
    pub fn next_u32(&mut self) -> u32 {
        if self.index >= N {
            self.twist();
        }
        let mut y = self.state[self.index];
        self.index += 1;
        self.drawn += 1;
        y ^= y >> 11;
        y ^= (y << 7) & 0x9d2c_5680;
        y ^= (y << 15) & 0xefc6_0000;
        y ^= y >> 18;
        y
    }

    /// A double in [0, 1) with 53 random bits: `genrand_res53`, which is what `rand` returns.
    pub fn next_f64(&mut self) -> f64 {
        let a = f64::from(self.next_u32() >> 5);
        let b = f64::from(self.next_u32() >> 6);
        (a * 67_108_864.0 + b) * (1.0 / 9_007_199_254_740_992.0)
    }
}

fn seed_words(seed: u64) -> Vec<u32> {
    let lo = (seed & 0xffff_ffff) as u32;
    let hi = (seed >> 32) as u32;
    if hi == 0 { vec![lo] } else { vec![lo, hi] }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_1_matches_octave_twister_check_values() {
        let mut mt = Mt19937::dissertation(1);
        let expected = [
            0.134_364_244_112_401_22,
            0.847_433_736_937_232_67,
            0.763_774_618_976_614_03,
            0.255_069_025_739_421_7,
            0.495_435_087_091_940_95,
        ];
        for e in expected {
            assert_eq!(mt.next_f64().to_bits(), f64::to_bits(e));
        }
    }

    #[test]
    fn seed_7_matches_octave_twister_check_values() {
        let mut mt = Mt19937::dissertation(7);
        assert_eq!(mt.next_f64(), 0.323_832_764_833_162_37);
        assert_eq!(mt.next_f64(), 0.150_849_173_924_501_92);
    }

    #[test]
    fn reference_init_by_array_output_matches_mt19937ar() {
        // First outputs of mt19937ar.c's main(): init_by_array({0x123, 0x234, 0x345, 0x456}).
        let mut mt = Mt19937::from_key(&[0x123, 0x234, 0x345, 0x456]);
        let first = [
            1_067_595_299u32,
            955_945_823,
            477_289_528,
            4_107_218_783,
            4_228_976_476,
        ];
        for e in first {
            assert_eq!(mt.next_u32(), e);
        }
    }

    #[test]
    fn per_robot_streams_differ_between_robots_and_from_the_shared_stream() {
        let a = Mt19937::per_robot(1, RobotId::FIRST).next_u32();
        let b = Mt19937::per_robot(1, RobotId::from_index(1)).next_u32();
        let c = Mt19937::dissertation(1).next_u32();
        assert_ne!(a, b);
        assert_ne!(a, c);
        assert_eq!(a, Mt19937::per_robot(1, RobotId::FIRST).next_u32());
    }

    #[test]
    fn draws_stay_in_the_unit_interval() {
        let mut mt = Mt19937::dissertation(42);
        for _ in 0..10_000 {
            let u = mt.next_f64();
            assert!((0.0..1.0).contains(&u));
        }
    }

    fn through_a_checkpoint(mt: &Mt19937) -> (Mt19937, usize) {
        let bytes = crate::run::record::encode_state(mt);
        let (back, used) = crate::run::record::decode_state::<Mt19937, { 1 << 20 }>(&bytes, "mt")
            .expect("decodes");
        assert_eq!(used, bytes.len());
        (back, bytes.len())
    }

    #[test]
    fn a_checkpointed_stream_goes_on_as_the_stream_itself() {
        // Around twists (0, 623, 624, 625 words drawn) and over many of them.
        for drawn in [0u64, 1, 623, 624, 625, 1_248, 10_001, 100_000] {
            for mut mt in [
                Mt19937::per_robot(9, RobotId::from_index(2)),
                Mt19937::from_u32(77),
            ] {
                for _ in 0..drawn {
                    mt.next_u32();
                }
                let (mut back, size) = through_a_checkpoint(&mt);
                assert!(size < 64, "{drawn} words drawn: {size} bytes");
                for _ in 0..2_000 {
                    assert_eq!(back.next_u32(), mt.next_u32(), "{drawn} words drawn");
                }
            }
        }
    }

    #[test]
    fn a_long_drawn_stream_is_kept_as_its_words_and_goes_on() {
        let mut mt = Mt19937::sensing(3, RobotId::FIRST, 40);
        mt.skip(MAX_REPLAYED_WORDS + 5);
        let (mut back, size) = through_a_checkpoint(&mt);
        assert!(size > 4 * N, "{size} bytes");
        for _ in 0..2_000 {
            assert_eq!(back.next_u32(), mt.next_u32());
        }
        // And so it stays, since its seed is no longer known.
        assert!(through_a_checkpoint(&back).1 > 4 * N);
    }

    #[test]
    fn skipping_draws_the_same_state_as_drawing() {
        let mut a = Mt19937::dissertation(5);
        let mut b = a.clone();
        for _ in 0..3_000 {
            a.next_u32();
        }
        b.skip(3_000);
        assert_eq!(a.next_u32(), b.next_u32());
    }

    #[test]
    fn a_forged_checkpoint_cannot_hold_its_reader() {
        let decode = |saved: SavedMt| {
            let bytes = crate::run::record::encode_state(&saved);
            crate::run::record::decode_state::<Mt19937, { 1 << 20 }>(&bytes, "mt").map(|_| ())
        };
        let err = decode(SavedMt::Replay {
            seeding: Seeding::Word(1),
            drawn: u64::MAX,
        })
        .expect_err("refused");
        assert!(err.contains("replayed over"), "{err}");
        let err = decode(SavedMt::Replay {
            seeding: Seeding::Key(vec![1; 10_000]),
            drawn: 1,
        })
        .expect_err("refused");
        assert!(err.contains("seed key"), "{err}");
        let err = decode(SavedMt::State {
            state: vec![0; 3],
            index: 0,
        })
        .expect_err("refused");
        assert!(err.contains("624"), "{err}");
    }
}
