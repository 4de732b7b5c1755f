//! A suggestion written into the model's own text (`relax --write`): only the changed
//! `dofs:` (and `lateral:`) values are replaced, each marked with a comment saying what it
//! was and what it frees, so that the file's comments, layout, name and description stay as
//! the designer wrote them. The edited text is loaded again and checked to give exactly the
//! suggestion's freedoms.

use super::Suggestion;
use crate::MobilityError;
use quasistatic_model::{Dof, JointDofs, Model, SourceFile};

/// The model's source text with `suggestion` applied in place (see the module
/// documentation).
///
/// Errors: [`MobilityError::Edit`] when the model has no source text (built in code: write
/// [`apply`](super::apply)'s schema instead), or a changed joint's `dofs:` or contact's
/// `lateral:` cannot be found in it.
pub fn edit_source(model: &Model, suggestion: &Suggestion) -> Result<String, MobilityError> {
    let src = model.source().ok_or_else(|| MobilityError::Edit {
        item: model.name().to_string(),
        reason: "the model has no source text (it was built in code)",
    })?;
    let mut edits: Vec<(usize, usize, String)> = Vec::new();
    for change in &suggestion.changes {
        let fail = |reason| MobilityError::Edit {
            item: change.joint.clone(),
            reason,
        };
        let id = model
            .joint_id(&change.joint)
            .ok_or(fail("no joint or contact of that name"))?;
        let joint = &model.joints()[id.0];
        let freed: Vec<&str> = change.reasons.iter().map(|r| r.dof.name()).collect();
        let section = if joint.contact.is_some() {
            "contacts"
        } else {
            "joints"
        };
        let (start, end) =
            item(src, section, &change.joint).ok_or(fail("its item is not in the file"))?;
        if joint.contact.is_some() {
            let (at, len) = value(src, "lateral", start, end)
                .ok_or(fail("its `lateral: true` is not in the file"))?;
            let note = format!(
                "false /* relaxed by quasistatic relax: was {}; frees {} */",
                &src.text[at..at + len],
                freed.join(", ")
            );
            edits.push((at, len, note));
            continue;
        }
        let (at, len) =
            value(src, "dofs", start, end).ok_or(fail("its `dofs:` is not in the file"))?;
        let mut text = shorthand(&change.to);
        // An angle about the joint's only rotation needs its axis once the joint frees more.
        let has = |key| value(src, key, start, end).is_some();
        if has("angle")
            && !has("angle_axis")
            && !has("angles")
            && let Some(c) = joint.coordinates.first()
        {
            text.push_str(&format!(", angle_axis: {}", c.axis.name()));
        }
        text.push_str(&format!(
            " /* relaxed by quasistatic relax: was {}; frees {} */",
            &src.text[at..at + len],
            freed.join(", ")
        ));
        edits.push((at, len, text));
    }
    edits.sort_by_key(|(at, _, _)| std::cmp::Reverse(*at));
    let mut text = src.text.clone();
    for (at, len, with) in edits {
        text.replace_range(at..at + len, &with);
    }
    check(&text, &src.name, suggestion)?;
    Ok(text)
}

/// The edited text gives every changed joint the suggested freedoms and every changed
/// contact a free lateral translation.
fn check(text: &str, file: &str, suggestion: &Suggestion) -> Result<(), MobilityError> {
    let edited = quasistatic_model::load_str(text, file)?;
    for change in &suggestion.changes {
        let same = edited
            .joint_id(&change.joint)
            .map(|j| edited.joints()[j.0].dofs == JointDofs::from_dofs(&change.to));
        if same != Some(true) {
            return Err(MobilityError::Edit {
                item: change.joint.clone(),
                reason: "the edited file does not give it the suggested freedoms",
            });
        }
    }
    Ok(())
}

/// The shortest shorthand of a set of free axes (`Revolute(Y)`, `Spherical`, ...).
fn shorthand(free: &[Dof]) -> String {
    let axis = |d: &Dof| d.name()[1..].to_uppercase();
    let rotations: Vec<&Dof> = free.iter().filter(|d| d.is_rotation()).collect();
    let translations: Vec<&Dof> = free.iter().filter(|d| !d.is_rotation()).collect();
    match (translations.as_slice(), rotations.as_slice()) {
        ([], []) => "Fixed".into(),
        ([], [r]) => format!("Revolute({})", axis(r)),
        ([t], []) => format!("Prismatic({})", axis(t)),
        ([t], [r]) if t.axis() == r.axis() => format!("Cylindrical({})", axis(t)),
        ([], [_, _, _]) => "Spherical".into(),
        ([t], [_, _, _]) => format!("SphericalSlider({})", axis(t)),
        _ => format!(
            "Dofs([{}])",
            free.iter().map(|d| d.name()).collect::<Vec<_>>().join(", ")
        ),
    }
}

/// The byte range of the item named `name` in the section `section`: from its opening
/// parenthesis to its closing one, strings and comments skipped.
fn item(src: &SourceFile, section: &str, name: &str) -> Option<(usize, usize)> {
    let (s, _) = src.find_key(section, 0)?;
    let (at, _) = src.find_quoted(name, s)?;
    let bytes = src.text.as_bytes();
    let open = src.text[..at].rfind('(')?;
    let mut depth = 0usize;
    let mut k = open;
    while k < bytes.len() {
        match bytes[k] {
            b'"' => {
                k += 1;
                while k < bytes.len() && bytes[k] != b'"' {
                    k += if bytes[k] == b'\\' { 2 } else { 1 };
                }
            }
            b'/' if bytes.get(k + 1) == Some(&b'/') => {
                while k < bytes.len() && bytes[k] != b'\n' {
                    k += 1;
                }
            }
            b'/' if bytes.get(k + 1) == Some(&b'*') => {
                k += 2;
                while k + 1 < bytes.len() && !(bytes[k] == b'*' && bytes[k + 1] == b'/') {
                    k += 1;
                }
                k += 1;
            }
            b'(' | b'[' => depth += 1,
            b')' | b']' => {
                depth = depth.checked_sub(1)?;
                if depth == 0 {
                    return Some((open, k + 1));
                }
            }
            _ => {}
        }
        k += 1;
    }
    None
}

/// The byte span of the value of `key` inside `[start, end)`: a word with its balanced
/// parentheses (`Revolute(Y)`, `Dofs([Tx, Ry])`, `true`, `"a"`).
fn value(src: &SourceFile, key: &str, start: usize, end: usize) -> Option<(usize, usize)> {
    let (k, len) = src.find_key(key, start)?;
    if k >= end {
        return None;
    }
    let bytes = src.text.as_bytes();
    let mut at = k + len;
    while at < end && (bytes[at] == b':' || bytes[at].is_ascii_whitespace()) {
        at += 1;
    }
    let mut e = at;
    if bytes.get(e) == Some(&b'"') {
        e += 1;
        while e < end && bytes[e] != b'"' {
            e += 1;
        }
        return Some((at, e + 1 - at));
    }
    while e < end && (bytes[e].is_ascii_alphanumeric() || bytes[e] == b'_') {
        e += 1;
    }
    if bytes.get(e) == Some(&b'(') {
        let mut depth = 0usize;
        while e < end {
            match bytes[e] {
                b'(' | b'[' => depth += 1,
                b')' | b']' => {
                    depth -= 1;
                    if depth == 0 {
                        e += 1;
                        break;
                    }
                }
                _ => {}
            }
            e += 1;
        }
    }
    (e > at).then_some((at, e - at))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shorthands_are_the_shortest_names() {
        use Dof::*;
        assert_eq!(shorthand(&[Ry]), "Revolute(Y)");
        assert_eq!(shorthand(&[Rx, Ry, Rz]), "Spherical");
        assert_eq!(shorthand(&[Tz, Rx, Ry, Rz]), "SphericalSlider(Z)");
        assert_eq!(shorthand(&[Tz, Rz]), "Cylindrical(Z)");
        assert_eq!(shorthand(&[Rx, Ry]), "Dofs([Rx, Ry])");
        assert_eq!(shorthand(&[]), "Fixed");
    }
}
