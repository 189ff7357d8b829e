//! Names in world files go into file names (`<sensor>_left.png`, `<world>.rrd`), recording
//! ids and entity paths: they must be plain words, never paths. A name like `../escaped`
//! would write outside the output directory, and `a/b c` would make a directory.

/// The longest name.
pub const MAX_NAME_LEN: usize = 64;

/// Whether `name` is 1–64 characters of `A-Z a-z 0-9 - _ .`, not starting with a dot or a
/// dash (no path separators, no `..`, no spaces, nothing a shell or a file system reads
/// specially).
pub fn is_valid(name: &str) -> bool {
    !name.is_empty()
        && name.len() <= MAX_NAME_LEN
        && name.chars().all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
        && !name.starts_with(['.', '-'])
}

/// The rule, for an error about `name`.
pub fn rule(name: &str) -> String {
    format!("{name:?} is not a valid name: use 1-{MAX_NAME_LEN} characters of A-Z a-z 0-9 - _ . (not starting with . or -); names become file names")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plain_words_pass_and_paths_do_not() {
        for ok in ["kr16_stereo", "bumblebee2", "part_07", "meka-conveyor", "v1.2"] {
            assert!(is_valid(ok), "{ok}");
        }
        for bad in ["", "../escaped", "../x", "a/b c", "a b", "/abs", "..", ".hidden", "-rf", "a\\b", "é", &"x".repeat(65)] {
            assert!(!is_valid(bad), "{bad:?}");
        }
        assert!(rule("../x").contains("\"../x\" is not a valid name"));
    }
}
