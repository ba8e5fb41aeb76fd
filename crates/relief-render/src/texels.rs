//! Texel encodings shared by the upload and the CPU twins: half floats and the horizon map's
//! mip chain.

/// IEEE half-precision bits of `x` (round to nearest even), for Rgba16Float uploads.
pub(crate) fn f16_bits(x: f32) -> u16 {
    let b = x.to_bits();
    let sign = ((b >> 16) & 0x8000) as u16;
    let exp = ((b >> 23) & 0xff) as i32;
    let mant = b & 0x7f_ffff;
    if exp == 0xff {
        return sign | 0x7c00 | if mant != 0 { 0x200 } else { 0 };
    }
    let e = exp - 127 + 15;
    if e >= 0x1f {
        return sign | 0x7c00;
    }
    if e <= 0 {
        if e < -10 {
            return sign;
        }
        let m = mant | 0x80_0000;
        let shift = (14 - e) as u32;
        let half = 1u32 << (shift - 1);
        let r = m >> shift;
        let rem = m & ((1 << shift) - 1);
        let r = if rem > half || (rem == half && r & 1 == 1) { r + 1 } else { r };
        return sign | r as u16;
    }
    let r = (e as u32) << 10 | (mant >> 13);
    let rem = mant & 0x1fff;
    let r = if rem > 0x1000 || (rem == 0x1000 && r & 1 == 1) { r + 1 } else { r };
    sign | r as u16
}


/// The value of IEEE half-precision bits `h`.
pub(crate) fn f16_to_f32(h: u16) -> f32 {
    let sign = if h & 0x8000 != 0 { -1.0 } else { 1.0 };
    let exp = i32::from((h >> 10) & 0x1f);
    let mant = f32::from(h & 0x3ff);
    sign * match exp {
        0 => mant * 2f32.powi(-24),
        0x1f => if mant == 0.0 { f32::INFINITY } else { f32::NAN },
        e => (1.0 + mant / 1024.0) * 2f32.powi(e - 15),
    }
}

/// The horizon map's mip chain, level 0 first: per level `k`, the `max(1, w >> k) x
/// max(1, h >> k)` means of `sin(alpha)` over the 2x2 (at an odd edge: 2x1, 1x2 or 1x1) texels of
/// level `k - 1` it covers, every direction apart; each level as `directions` values a texel.
pub(crate) fn horizon_mips(map: &relief_horizon::HorizonMap) -> Vec<(u32, u32, Vec<f32>)> {
    let d = map.directions().count() as usize;
    let mut levels = vec![(map.width(), map.height(), map.as_slice().to_vec())];
    while let Some((w, h, prev)) = levels.last().filter(|(w, h, _)| *w > 1 || *h > 1) {
        let (w, h) = (*w, *h);
        let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
        let mut next = vec![0f32; (nw * nh) as usize * d];
        for j in 0..nh {
            for i in 0..nw {
                let xs: Vec<u32> = (2 * i..(2 * i + 2).min(w)).collect();
                let ys: Vec<u32> = (2 * j..(2 * j + 2).min(h)).collect();
                let n = (xs.len() * ys.len()) as f32;
                for k in 0..d {
                    let sum: f32 = ys.iter().flat_map(|&y| xs.iter().map(move |&x| (x, y))).map(|(x, y)| prev[((y * w + x) as usize) * d + k]).sum();
                    next[((j * nw + i) as usize) * d + k] = sum / n;
                }
            }
        }
        levels.push((nw, nh, next));
    }
    levels
}

