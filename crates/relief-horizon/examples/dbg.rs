#[path = "../tests/common/mod.rs"]
mod common;
use relief_field::{Edge, Surface};
use relief_horizon::*;
fn main() {
    for (field, amp) in [(common::waves(40, 40, 5, 3, 9), 0.05), (common::waves(36, 20, 5, 3, 4), 0.05), (common::waves(64, 64, 8, 6, 4), 0.05)] {
    for edge in [Edge::Clamp, Edge::Wrap] {
        let s = Surface::new(field.clone(), amp, edge).unwrap();
        let o = HorizonOptions::new(Directions::Sixteen);
        let (a, b) = (bake(&s, &o, Method::Sweep), bake(&s, &o, Method::March));
        let (w,h) = field.size();
        let mut worst = 0f32; let mut sum = 0f64; let mut n = 0;
        for j in 0..h { for i in 0..w { for k in 0..16 {
            let d = (a.alpha_degrees(i,j,k) - b.alpha_degrees(i,j,k)).abs();
            worst = worst.max(d); sum += d as f64; n += 1;
        }}}
        println!("{w}x{h} {edge:?}: max {worst:.4} mean {:.5}", sum / n as f64);
    }}
}
