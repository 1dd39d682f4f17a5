//! Range checks shared by the parameter structs: each returns the first
//! value out of range, by name, in the order given.

/// A parameter out of range: its name and value.
pub type OutOfRange = (&'static str, f64);

/// Every value finite and `> 0`.
pub fn positive(items: &[(&'static str, f64)]) -> Result<(), OutOfRange> {
    first_failing(items, |v| v > 0.0)
}

/// Every value finite and `≥ 0`.
pub fn nonnegative(items: &[(&'static str, f64)]) -> Result<(), OutOfRange> {
    first_failing(items, |v| v >= 0.0)
}

fn first_failing(
    items: &[(&'static str, f64)],
    ok: impl Fn(f64) -> bool,
) -> Result<(), OutOfRange> {
    match items.iter().find(|(_, v)| !(v.is_finite() && ok(*v))) {
        Some(&bad) => Err(bad),
        None => Ok(()),
    }
}
