//! SI units by name, with the exponents of the seven SI base units plus rad
//! that `<BaseUnit>` wants. Interfaces are SI everywhere, so a unit name that
//! is not in this table is a mistake to report, not to guess.

use crate::model_description::BaseUnit;

/// Exponents (kg, m, s, A, K, mol, cd, rad) of the units the project uses.
const TABLE: &[(&str, [i32; 8])] = &[
    ("1", [0, 0, 0, 0, 0, 0, 0, 0]),
    ("s", [0, 0, 1, 0, 0, 0, 0, 0]),
    ("1/s", [0, 0, -1, 0, 0, 0, 0, 0]),
    ("Hz", [0, 0, -1, 0, 0, 0, 0, 0]),
    ("m", [0, 1, 0, 0, 0, 0, 0, 0]),
    ("m2", [0, 2, 0, 0, 0, 0, 0, 0]),
    ("m3", [0, 3, 0, 0, 0, 0, 0, 0]),
    ("m/s", [0, 1, -1, 0, 0, 0, 0, 0]),
    ("m/s2", [0, 1, -2, 0, 0, 0, 0, 0]),
    ("kg", [1, 0, 0, 0, 0, 0, 0, 0]),
    ("kg/s", [1, 0, -1, 0, 0, 0, 0, 0]),
    ("N", [1, 1, -2, 0, 0, 0, 0, 0]),
    ("N/m", [1, 0, -2, 0, 0, 0, 0, 0]),
    ("N.s/m", [1, 0, -1, 0, 0, 0, 0, 0]),
    ("Pa", [1, -1, -2, 0, 0, 0, 0, 0]),
    ("K", [0, 0, 0, 0, 1, 0, 0, 0]),
    ("J/(kg.K)", [0, 2, -2, 0, -1, 0, 0, 0]),
    // heat-transfer coefficient times area hA
    ("W/K", [1, 2, -3, 0, -1, 0, 0, 0]),
    // ISO 6358 sonic conductance C
    ("m3/(s.Pa)", [-1, 4, 1, 0, 0, 0, 0, 0]),
    ("V", [1, 2, -3, -1, 0, 0, 0, 0]),
    ("V/s", [1, 2, -4, -1, 0, 0, 0, 0]),
    ("A", [0, 0, 0, 1, 0, 0, 0, 0]),
    ("Ohm", [1, 2, -3, -2, 0, 0, 0, 0]),
    ("H", [1, 2, -2, -2, 0, 0, 0, 0]),
    ("F", [-1, -2, 4, 2, 0, 0, 0, 0]),
    ("Wb", [1, 2, -2, -1, 0, 0, 0, 0]),
    ("T", [1, 0, -2, -1, 0, 0, 0, 0]),
    ("A/m", [0, -1, 0, 1, 0, 0, 0, 0]),
    ("H/m", [1, 1, -2, -2, 0, 0, 0, 0]),
    ("m/V", [-1, -1, 3, 1, 0, 0, 0, 0]),
    ("1/V", [-1, -2, 3, 1, 0, 0, 0, 0]),
    ("V/m", [1, 1, -3, -1, 0, 0, 0, 0]),
    ("V/(m.s)", [1, 1, -4, -1, 0, 0, 0, 0]),
    ("rad", [0, 0, 0, 0, 0, 0, 0, 1]),
];

/// The `<BaseUnit>` of a unit name, or `None` for a name not in the table.
pub fn base_unit(name: &str) -> Option<BaseUnit> {
    TABLE.iter().find(|(n, _)| *n == name).map(|(_, e)| {
        let nz = |v: i32| (v != 0).then_some(v);
        BaseUnit {
            kg: nz(e[0]),
            m: nz(e[1]),
            s: nz(e[2]),
            a: nz(e[3]),
            k: nz(e[4]),
            mol: nz(e[5]),
            cd: nz(e[6]),
            rad: nz(e[7]),
            factor: None,
            offset: None,
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pascal_is_newton_per_square_metre() {
        let pa = base_unit("Pa").unwrap();
        assert_eq!((pa.kg, pa.m, pa.s), (Some(1), Some(-1), Some(-2)));
    }

    #[test]
    fn dimensionless_has_no_exponents_and_unknown_is_none() {
        let one = base_unit("1").unwrap();
        assert_eq!(one, BaseUnit::default());
        assert!(base_unit("furlong").is_none());
    }

    #[test]
    fn names_are_unique() {
        for (i, (a, _)) in TABLE.iter().enumerate() {
            assert!(TABLE[i + 1..].iter().all(|(b, _)| a != b), "{a} twice");
        }
    }
}
