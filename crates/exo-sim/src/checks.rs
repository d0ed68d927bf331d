//! Checks of the scalar settings that enter through a front end (the Python binding, the
//! closed-loop builders here, a Rust application): each returns the value, or a message that
//! names the argument, what was expected and what was given, in one wording for every caller.

/// `x` when it is finite and > 0, else `"{name}: expected a finite number > 0 {unit}, got {x}"`
/// (`unit` empty for a pure number).
pub fn positive(name: &str, x: f64, unit: &str) -> Result<f64, String> {
    positive_quantity(name, "number", x, unit)
}

/// `x` when it is finite and > 0, else
/// `"{name}: expected a finite {quantity} > 0 {unit}, got {x}"` (`unit` empty for a pure
/// number), for a value better named than "number" (a body height, a body mass).
pub fn positive_quantity(name: &str, quantity: &str, x: f64, unit: &str) -> Result<f64, String> {
    if x.is_finite() && x > 0.0 {
        return Ok(x);
    }
    let unit = if unit.is_empty() { String::new() } else { format!(" {unit}") };
    Err(format!("{name}: expected a finite {quantity} > 0{unit}, got {x}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn positive_values_pass_and_others_are_named() {
        assert_eq!(positive("dt", 1e-3, "s"), Ok(1e-3));
        assert_eq!(positive("dt", -1.0, "s"), Err("dt: expected a finite number > 0 s, got -1".to_string()));
        assert_eq!(positive("dt", 0.0, "s"), Err("dt: expected a finite number > 0 s, got 0".to_string()));
        assert_eq!(
            positive("scale", f64::NAN, ""),
            Err("scale: expected a finite number > 0, got NaN".to_string())
        );
        assert_eq!(
            positive_quantity("mass", "body mass", f64::INFINITY, "kg"),
            Err("mass: expected a finite body mass > 0 kg, got inf".to_string())
        );
        assert_eq!(positive_quantity("height", "body height", 1.75, "m"), Ok(1.75));
    }
}
