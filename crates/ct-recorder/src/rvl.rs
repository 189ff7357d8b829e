//! RVL, the lossless depth codec of Wilson (2017, "Fast Lossless Depth Image Compression"):
//! runs of zero (no data) pixels, then runs of valid pixels each stored as the zig-zag
//! delta from the previous valid pixel, every count and delta in variable-length 3-bit
//! groups (a nibble each, its top bit saying "more follows"), nibbles packed eight to a
//! 32-bit word from the top. A smooth surface costs about a nibble a pixel instead of two
//! bytes, and no data costs nearly nothing.
//!
//! The stream is wrapped as ROS's `compressedDepth` payload for 16-bit depth, the form
//! the Rerun viewer's `application/rvl` decoder reads: a 12-byte configuration header
//! (format word, two inverse-depth quantisation parameters, zero for 16-bit data), width and
//! height as little-endian `u32`, then the RVL words, little-endian.

/// Encodes a row-major `width × height` image of 16-bit depths (0 = none).
pub(crate) fn encode(width: u32, height: u32, pixels: &[u16]) -> Vec<u8> {
    debug_assert_eq!(pixels.len(), width as usize * height as usize);
    let mut out = Vec::with_capacity(20 + pixels.len() / 2);
    out.extend_from_slice(&0i32.to_le_bytes());
    out.extend_from_slice(&0f32.to_le_bytes());
    out.extend_from_slice(&0f32.to_le_bytes());
    out.extend_from_slice(&width.to_le_bytes());
    out.extend_from_slice(&height.to_le_bytes());
    let mut w = Nibbles { out, word: 0, filled: 0 };
    let mut previous: i32 = 0;
    let mut i = 0;
    while i < pixels.len() {
        let zeros = pixels[i..].iter().take_while(|&&v| v == 0).count();
        i += zeros;
        let valid = pixels[i..].iter().take_while(|&&v| v != 0).count();
        w.vle(zeros as u32);
        w.vle(valid as u32);
        for &v in &pixels[i..i + valid] {
            let delta = i32::from(v) - previous;
            w.vle(((delta << 1) ^ (delta >> 31)) as u32);
            previous = i32::from(v);
        }
        i += valid;
    }
    w.finish()
}

struct Nibbles {
    out: Vec<u8>,
    word: u32,
    filled: u32,
}

impl Nibbles {
    fn nibble(&mut self, n: u32) {
        self.word = (self.word << 4) | (n & 0xF);
        self.filled += 1;
        if self.filled == 8 {
            self.out.extend_from_slice(&self.word.to_le_bytes());
            self.word = 0;
            self.filled = 0;
        }
    }

    fn vle(&mut self, mut value: u32) {
        loop {
            let low = value & 0x7;
            value >>= 3;
            if value == 0 {
                self.nibble(low);
                return;
            }
            self.nibble(low | 0x8);
        }
    }

    fn finish(mut self) -> Vec<u8> {
        if self.filled > 0 {
            let word = self.word << (4 * (8 - self.filled));
            self.out.extend_from_slice(&word.to_le_bytes());
        }
        self.out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rerun's own decoder reads back exactly what was encoded.
    fn round_trip(width: u32, height: u32, pixels: &[u16]) -> usize {
        let bytes = encode(width, height, pixels);
        let meta = re_rvl::RosRvlMetadata::parse(&bytes).expect("header");
        assert_eq!((meta.width, meta.height), (width, height));
        assert!(!meta.has_quantization());
        let decoded = re_rvl::decode_rvl_with_quantization(&bytes, &meta).expect("decodes");
        let back: Vec<u16> = decoded.iter().map(|&v| v as u16).collect();
        assert_eq!(back, pixels);
        bytes.len()
    }

    #[test]
    fn images_round_trip_through_the_viewers_decoder() {
        round_trip(5, 1, &[0, 1200, 1201, 0, 800]);
        round_trip(3, 2, &[0; 6]);
        round_trip(2, 2, &[u16::MAX, 1, u16::MAX, 65000]);
        round_trip(1, 1, &[7]);
        // A noisy plane with holes and a step: about a byte a pixel, not two.
        let (w, h) = (64u32, 48u32);
        let mut state = 12345u32;
        let pixels: Vec<u16> = (0..w * h)
            .map(|k| {
                state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                let noise = (state >> 29) as u16;
                if k % 97 == 0 { 0 } else if k % w < 20 { 970 + noise } else { 1000 + noise }
            })
            .collect();
        let n = round_trip(w, h, &pixels);
        assert!(n < (w * h) as usize * 2 * 2 / 3, "{n} bytes for {} pixels", w * h);
    }
}
