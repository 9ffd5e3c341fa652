//! R1: the kd-tree visits every primitive whose box a ray crosses (checked
//! against testing every box), including rays starting on a split plane.

use glam::Vec3;
use sylva::bsp::*;

#[test]
fn traversal_finds_every_box_the_ray_crosses() {
    // A flat grid of zero-thickness boxes (terrain triangles) and one tall box;
    // the eye at x = 0 and z = 14 lies on split planes.
    let mut boxes = Vec::new();
    for j in 0..4 {
        for i in 0..4 {
            for _ in 0..2 {
                let (x0, z0) = (-20.0 + i as f32 * 10.0, -20.0 + j as f32 * 10.0);
                boxes.push(Aabb {
                    lo: Vec3::new(x0, 0.0, z0),
                    hi: Vec3::new(x0 + 10.0, 0.0, z0 + 10.0),
                });
            }
        }
    }
    boxes.push(Aabb {
        lo: Vec3::new(-3.0, 0.0, -2.0),
        hi: Vec3::new(3.0, 4.0, 2.0),
    });
    let bsp = Bsp::build(&boxes);
    let mut rng = sylva::rng::Pcg32::seeded(1);
    for o in [
        Vec3::new(0.0, 2.0, 14.0),
        Vec3::new(0.0, 2.0, 0.0),
        Vec3::new(5.0, 1.0, -5.0),
        Vec3::new(-30.0, 3.0, 2.0),
    ] {
        for _ in 0..3000 {
            let d = Vec3::new(
                rng.range(-1.0, 1.0),
                rng.range(-0.5, 0.5),
                rng.range(-1.0, 1.0),
            )
            .normalize();
            let inv = Vec3::new(1.0 / d.x, 1.0 / d.y, 1.0 / d.z);
            let want: Vec<u32> = (0..boxes.len() as u32)
                .filter(|&i| {
                    boxes[i as usize]
                        .clip_ray(o, inv, 0.0, f32::INFINITY)
                        .is_some()
                })
                .collect();
            let mut got = Vec::new();
            bsp.traverse(o, d, 0.0, f32::INFINITY, &mut |p, _, _| {
                got.extend_from_slice(p);
                Visit::Continue
            });
            got.sort_unstable();
            got.dedup();
            for w in &want {
                assert!(got.contains(w), "origin {o}, direction {d}: box {w} missed");
            }
        }
    }
}
