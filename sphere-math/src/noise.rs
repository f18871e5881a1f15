//! Deterministic Gaussian sensor noise: xoshiro256** seeded through splitmix64, Box-Muller pairs.
//! Hand-written so the generator's whole state is four words the FMU can serialize.

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Noise {
    s: [u64; 4],
}

fn splitmix64(x: &mut u64) -> u64 {
    *x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *x;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

impl Noise {
    pub fn seeded(seed: i64) -> Noise {
        let mut x = seed as u64;
        Noise {
            s: [
                splitmix64(&mut x),
                splitmix64(&mut x),
                splitmix64(&mut x),
                splitmix64(&mut x),
            ],
        }
    }

    pub fn from_words(s: [u64; 4]) -> Option<Noise> {
        // The all-zero state is the generator's one fixed point: never produced by seeding.
        (s != [0; 4]).then_some(Noise { s })
    }

    pub fn words(&self) -> [u64; 4] {
        self.s
    }

    fn next_u64(&mut self) -> u64 {
        let result = self.s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = self.s[1] << 17;
        self.s[2] ^= self.s[0];
        self.s[3] ^= self.s[1];
        self.s[1] ^= self.s[2];
        self.s[0] ^= self.s[3];
        self.s[2] ^= t;
        self.s[3] = self.s[3].rotate_left(45);
        result
    }

    /// Uniform in (0, 1].
    fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) + 1) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Two independent standard normal draws.
    pub fn normal_pair(&mut self) -> (f64, f64) {
        let r = (-2.0 * libm::log(self.uniform())).sqrt();
        let (s, c) = crate::trig::sin_cos(std::f64::consts::TAU * self.uniform());
        (r * c, r * s)
    }
}
