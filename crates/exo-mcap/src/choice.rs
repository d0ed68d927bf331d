//! Options chosen by name (an encoding, a precision): one parser and one error text.

/// The one of `all` called `given` (by `name`), else an error naming the argument `arg`, the
/// choices and what was given: `arg: expected "a" or "b", got "x"`.
pub(crate) fn parse_choice<T: Copy>(
    arg: &str,
    given: &str,
    all: &[T],
    name: fn(T) -> &'static str,
) -> Result<T, String> {
    if let Some(&t) = all.iter().find(|&&t| name(t) == given) {
        return Ok(t);
    }
    let quoted: Vec<String> = all.iter().map(|&t| format!("{:?}", name(t))).collect();
    let choices = match quoted.split_last() {
        Some((last, [])) => last.clone(),
        Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
        None => "nothing".into(),
    };
    Err(format!("{arg}: expected {choices}, got {given:?}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn name(n: u8) -> &'static str {
        ["a", "b", "c"].get(usize::from(n)).copied().unwrap_or("?")
    }

    #[test]
    fn finds_by_name_and_names_the_choices() {
        assert_eq!(parse_choice("x", "b", &[0, 1, 2], name), Ok(1));
        assert_eq!(
            parse_choice("x", "d", &[0, 1], name),
            Err("x: expected \"a\" or \"b\", got \"d\"".into())
        );
        assert_eq!(
            parse_choice("x", "", &[0, 1, 2], name),
            Err("x: expected \"a\", \"b\" or \"c\", got \"\"".into())
        );
        assert_eq!(parse_choice("x", "d", &[0], name), Err("x: expected \"a\", got \"d\"".into()));
    }
}
