//! The readers of exported files (OBJ, texel grids): any bytes give data or
//! an error. The first byte chooses the reader; for a texel grid the rest is
//! split at the first zero byte into header and data.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&which, rest)) = data.split_first() else { return };
    if which % 2 == 0 {
        if let Ok(text) = std::str::from_utf8(rest) {
            if let Ok(o) = sylva::output::read_obj(text) {
                assert!(o.faces.iter().flatten().all(|&i| (i as usize) < o.positions.len()));
            }
        }
    } else {
        let cut = rest.iter().position(|&b| b == 0).unwrap_or(rest.len());
        if let Ok(header) = std::str::from_utf8(&rest[..cut]) {
            let body = if cut < rest.len() { &rest[cut + 1..] } else { &[][..] };
            if let Ok(g) = sylva::output::read_texel_grid(header, body) {
                assert_eq!(g.voxels.len(), (g.nu * g.nv * g.nw) as usize);
            }
        }
    }
});
