//! Shell-style name patterns for `--wheels`, `--passive` and `--lock`: `*` matches any run of
//! characters, `?` one character, everything else itself.

/// True when `name` matches `pattern`.
///
/// ```
/// use quasistatic_import::glob::matches;
/// assert!(matches("joint_STR_*", "joint_STR_left"));
/// assert!(matches("?_wheel", "l_wheel"));
/// assert!(!matches("*_wheel", "wheel_left"));
/// ```
pub fn matches(pattern: &str, name: &str) -> bool {
    let (p, n): (Vec<char>, Vec<char>) = (pattern.chars().collect(), name.chars().collect());
    // Iterative matching with one backtrack point (the last `*`): linear in practice.
    let (mut i, mut j) = (0, 0);
    let mut star: Option<(usize, usize)> = None;
    while j < n.len() {
        if i < p.len() && (p[i] == '?' || p[i] == n[j]) {
            i += 1;
            j += 1;
        } else if i < p.len() && p[i] == '*' {
            star = Some((i, j));
            i += 1;
        } else if let Some((si, sj)) = star {
            i = si + 1;
            j = sj + 1;
            star = Some((si, sj + 1));
        } else {
            return false;
        }
    }
    p[i..].iter().all(|&c| c == '*')
}

/// True when `name` matches one of `patterns`.
pub fn matches_any(patterns: &[String], name: &str) -> bool {
    patterns.iter().any(|p| matches(p, name))
}
