//! Deterministic synthetic frames (a rendered-like road scene and noise)
//! for accuracy checks and benchmarks beyond the reference files.

/// A road scene: sky gradient, horizon, a road trapezoid whose centre line
/// bends with `curve`, lane marks, kerbs and mild texture noise from `seed`.
pub fn road_scene(rows: usize, cols: usize, curve: f32, seed: u64) -> Vec<u8> {
    let mut rng = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    let mut noise = move || {
        rng = rng.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((rng >> 40) as f32 / (1u64 << 24) as f32) - 0.5
    };
    let horizon = rows as f32 * 0.42;
    let mut out = vec![0u8; rows * cols * 3];
    for r in 0..rows {
        for c in 0..cols {
            let (y, x) = (r as f32, c as f32);
            let mut rgb = if y < horizon {
                let t = y / horizon;
                [110.0 + 90.0 * t, 150.0 + 70.0 * t, 230.0 - 20.0 * t]
            } else {
                let depth = (y - horizon) / (rows as f32 - horizon); // 0 far .. 1 near
                let centre = cols as f32 * 0.5 + curve * cols as f32 * 0.4 * (1.0 - depth).powi(2);
                let half = cols as f32 * (0.04 + 0.46 * depth);
                let off = (x - centre).abs();
                if off < half {
                    let mark = off < half * 0.03 && ((depth * 40.0).fract() < 0.5);
                    if mark {
                        [235.0, 235.0, 220.0]
                    } else {
                        [85.0, 85.0, 90.0]
                    }
                } else if off < half * 1.08 {
                    [200.0, 60.0, 60.0]
                } else {
                    let stripes = (x * 0.15 + y * 0.05).sin() * 12.0;
                    [70.0 + stripes, 130.0 + stripes, 60.0]
                }
            };
            let n = noise() * 18.0;
            for v in rgb.iter_mut() {
                *v = (*v + n).clamp(0.0, 255.0);
            }
            out[(r * cols + c) * 3..(r * cols + c) * 3 + 3].copy_from_slice(&rgb.map(|v| v as u8));
        }
    }
    out
}

/// Uniform RGB noise (the hardest case for band-limited shortcuts).
pub fn noise(rows: usize, cols: usize, seed: u64) -> Vec<u8> {
    let mut s = seed ^ 0x9E37_79B9_7F4A_7C15;
    (0..rows * cols * 3)
        .map(|_| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 56) as u8
        })
        .collect()
}
