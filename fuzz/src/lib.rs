//! Decoding fuzzer bytes into the numbers and trajectories the structured
//! targets (`resample`, `replay`, `scenario_time`) feed the library: mostly
//! plausible values, so that the code past the input checks is reached, with
//! a share of raw and extreme floats (NaN, infinities, 1e300, subnormals).

use pedirl::trajectory::{Trajectory, TrajectorySample, TrajectorySet, TrajectorySource};

/// Extreme values a decoded number may take.
const SPECIAL: [f64; 12] = [
    0.0,
    -0.0,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::MIN_POSITIVE,
    1e300,
    -1e300,
    1e-300,
    f64::MAX,
    1e5,
    1e-12,
];

/// Most samples one decoded trajectory has.
const MAX_SAMPLES: usize = 2048;

/// A reader of fuzzer bytes that yields zeros once they run out.
pub struct Bytes<'a> {
    data: &'a [u8],
}

impl<'a> Bytes<'a> {
    /// Reads `data` from its start.
    pub fn new(data: &'a [u8]) -> Self {
        Self { data }
    }

    /// True when every byte is read.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// The next byte (0 past the end).
    pub fn byte(&mut self) -> u8 {
        let Some((&b, rest)) = self.data.split_first() else { return 0 };
        self.data = rest;
        b
    }

    /// The next two bytes, little-endian.
    pub fn u16(&mut self) -> u16 {
        u16::from_le_bytes([self.byte(), self.byte()])
    }

    /// Any f64: a raw bit pattern, an extreme value, or a 16-bit integer
    /// scaled by 1e-3 to 1e3.
    pub fn number(&mut self) -> f64 {
        let tag = self.byte();
        match tag % 8 {
            0 => f64::from_bits(u64::from_le_bytes(std::array::from_fn(|_| self.byte()))),
            1 => SPECIAL[usize::from(tag / 8) % SPECIAL.len()],
            k => f64::from(self.u16() as i16) * 10f64.powi(i32::from(k) - 5),
        }
    }

    /// A time step: mostly a positive one between 1 ms and 2.5 s, else any
    /// number.
    pub fn step(&mut self) -> f64 {
        let tag = self.byte();
        if tag < 224 {
            f64::from(tag + 1) * 0.01
        } else {
            self.number()
        }
    }

    /// A coordinate: mostly within 16 m of the origin (millimetre
    /// resolution), else any number.
    pub fn coordinate(&mut self) -> f64 {
        if self.byte() < 248 {
            f64::from(self.u16()) * 1e-3 - 16.0
        } else {
            self.number()
        }
    }

    /// Trajectories until the bytes run out.
    pub fn trajectories(&mut self) -> TrajectorySet {
        let mut trajectories = Vec::new();
        while !self.is_empty() {
            let id = u64::from(self.byte());
            let count = usize::from(self.u16()) % MAX_SAMPLES;
            let mut time = self.number();
            let mut samples = Vec::with_capacity(count);
            for _ in 0..count {
                if self.is_empty() {
                    break;
                }
                samples.push(TrajectorySample::at(time, [self.coordinate(), self.coordinate()]));
                time += self.step();
            }
            let source = TrajectorySource { origin: "fuzz".into(), kind: "fuzz".into() };
            trajectories.push(Trajectory { id, samples, source });
        }
        TrajectorySet { trajectories, frame_rate: None, description: "fuzz".into() }
    }
}
