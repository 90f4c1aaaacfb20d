//! `catmullrom`: the Catmull–Rom spline filter, Mitchell–Netravali with B = 0, C = ½, radius 2,
//! as Mitsuba 3's `catmullrom` (no parameters).

use crate::film::Rfilter;
use luz_core::props::{Props, Result};

pub fn create(_props: &mut Props) -> Result<Rfilter> {
    Ok(Rfilter::Mitchell { b: 0.0, c: 0.5 })
}

#[cfg(test)]
mod tests {
    use crate::film::Rfilter;

    #[test]
    fn catmull_rom_values() {
        let f = Rfilter::Mitchell { b: 0.0, c: 0.5 };
        assert_eq!(f.radius(), 2.0);
        // Catmull–Rom interpolates: 1 at 0, 0 at the other integers.
        assert!((f.eval(0.0) - 1.0).abs() < 1e-6);
        assert!(f.eval(1.0).abs() < 1e-6 && f.eval(-1.0).abs() < 1e-6);
        // Inner cubic 1.5|x|³ − 2.5|x|² + 1 and outer −0.5|x|³ + 2.5|x|² − 4|x| + 2.
        assert!((f.eval(0.5) - 0.5625).abs() < 1e-6);
        assert!((f.eval(1.5) - -0.0625).abs() < 1e-6);
        // Mitsuba 3.9.1's catmullrom.eval(x).
        let mitsuba = [
            (0.3f32, 0.8155f32),
            (0.75, 0.2265625),
            (1.3, -0.0735003),
            (1.75, -0.0234375),
        ];
        for (x, e) in mitsuba {
            assert!((f.eval(x) - e).abs() < 2e-6, "{x}");
        }
    }
}
