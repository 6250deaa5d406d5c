//! Sizes a URDF implies, bounded before the XML parser allocates them. roxmltree refuses
//! nested entity expansion (billion laughs) but not a large entity referenced many times;
//! the bound here is an over-estimate of the expanded text, computed from the declarations.

use std::collections::HashMap;

/// The largest URDF file read [bytes] (a 20 000-joint chain is 6 MB).
pub const MAX_URDF_BYTES: u64 = 64 << 20;
/// The largest transmission table read [bytes].
pub const MAX_TABLE_BYTES: u64 = 16 << 20;
/// The most text a URDF may expand to through its DTD's entities [bytes].
pub const MAX_EXPANDED_BYTES: u64 = 64 << 20;
/// The most XML nodes parsed (a 20 000-joint chain has about 260 000).
pub const MAX_XML_NODES: u32 = 4_000_000;

/// An entity whose references make the text exceed [`MAX_EXPANDED_BYTES`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Expansion {
    pub entity: String,
    /// Byte offset of its declaration.
    pub offset: usize,
    /// The estimated size of the whole expanded text (saturating).
    pub bytes: u64,
}

fn is_name_char(c: char) -> bool {
    c.is_alphanumeric() || matches!(c, '_' | '-' | '.' | ':') || !c.is_ascii()
}

/// Every `&name;` and `%name;` reference in `text` (character references `&#…;` excluded).
fn references(text: &str) -> impl Iterator<Item = &str> {
    text.match_indices(['&', '%']).filter_map(move |(k, _)| {
        let rest = &text[k + 1..];
        let end = rest.find(|c: char| !is_name_char(c))?;
        (end > 0 && rest[end..].starts_with(';')).then(|| &rest[..end])
    })
}

/// The declarations `<!ENTITY [%] name "value">` anywhere in the text (also inside other
/// entities' values, where a parameter entity could declare more): name → (the longest
/// value, its declaration's offset). External entities count as empty (none is resolved).
fn declarations(text: &str) -> HashMap<&str, (&str, usize)> {
    let mut decls: HashMap<&str, (&str, usize)> = HashMap::new();
    for (k, _) in text.match_indices("<!ENTITY") {
        let rest = text[k + 8..].trim_start();
        let rest = rest.strip_prefix('%').map_or(rest, str::trim_start);
        let Some(end) = rest.find(|c: char| !is_name_char(c)) else {
            continue;
        };
        let (name, rest) = rest.split_at(end);
        let rest = rest.trim_start();
        let value = match rest.chars().next() {
            Some(q @ ('"' | '\'')) => rest[1..].find(q).map_or(&rest[1..], |e| &rest[1..1 + e]),
            _ => "",
        };
        let entry = decls.entry(name).or_insert((value, k));
        if value.len() > entry.0.len() {
            *entry = (value, k);
        }
    }
    decls
}

/// Checks that the text's entities cannot expand it beyond [`MAX_EXPANDED_BYTES`].
pub fn check_expansion(text: &str) -> Result<(), Expansion> {
    if !text.contains("<!ENTITY") {
        return Ok(());
    }
    let decls = declarations(text);
    // Expanded size of each entity, memoized; a reference cycle saturates (roxmltree reports it).
    fn size<'t>(
        name: &'t str,
        decls: &HashMap<&'t str, (&'t str, usize)>,
        memo: &mut HashMap<&'t str, u64>,
        stack: &mut Vec<&'t str>,
    ) -> u64 {
        if let Some(&s) = memo.get(name) {
            return s;
        }
        let Some(&(value, _)) = decls.get(name) else { return 0 };
        if stack.contains(&name) || stack.len() > 64 {
            return u64::MAX;
        }
        stack.push(name);
        let mut total = value.len() as u64;
        for r in references(value) {
            if decls.contains_key(r) {
                total = total.saturating_add(size(r, decls, memo, stack));
            }
        }
        stack.pop();
        memo.insert(name, total);
        total
    }
    let mut memo = HashMap::new();
    let mut total = text.len() as u64;
    // What each entity's references add, to name the one that adds most.
    let mut added: HashMap<&str, u64> = HashMap::new();
    for r in references(text) {
        if !decls.contains_key(r) {
            continue;
        }
        let s = size(r, &decls, &mut memo, &mut Vec::new());
        total = total.saturating_add(s);
        let a = added.entry(r).or_insert(0);
        *a = a.saturating_add(s);
        if total > MAX_EXPANDED_BYTES {
            let (entity, _) = added
                .iter()
                .max_by_key(|(name, a)| (**a, std::cmp::Reverse(**name)))
                .map_or((r, 0), |(n, a)| (*n, *a));
            return Err(Expansion {
                entity: entity.to_string(),
                offset: decls.get(entity).map_or(0, |d| d.1),
                bytes: total,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flat_repetition_and_nesting_are_bounded_small_entities_pass() {
        let big = "x".repeat(1 << 20);
        let refs = "&big;".repeat(3000);
        let flat = format!("<!DOCTYPE r [<!ENTITY big \"{big}\">]><robot name=\"a\">{refs}</robot>");
        let e = check_expansion(&flat).unwrap_err();
        assert_eq!(e.entity, "big");
        assert!(e.bytes > MAX_EXPANDED_BYTES);
        let mut lol = String::from("<!DOCTYPE r [<!ENTITY l0 \"lol\">");
        for k in 1..10 {
            lol += &format!("<!ENTITY l{k} \"{}\">", format!("&l{};", k - 1).repeat(10));
        }
        lol += "]><robot>&l9;</robot>";
        assert!(check_expansion(&lol).is_err());
        // A parameter entity that declares the big one is seen too.
        let pe = format!("<!DOCTYPE r [<!ENTITY % pe \"<!ENTITY big '{big}'>\"> %pe;]><robot>{refs}</robot>");
        assert_eq!(check_expansion(&pe).unwrap_err().entity, "big");
        let ok = "<!DOCTYPE r [<!ENTITY pi \"3.14159\">]><robot><a v=\"&pi; &pi;\"/>&#65;&amp;</robot>";
        assert_eq!(check_expansion(ok), Ok(()), "{ok}");
    }
}
