//! The layout shows the direction of use: no library module uses a module
//! listed after it in lib.rs (so there are no import cycles between them),
//! and the binary's `cli` reaches the library only through `pedirl::`.

use std::path::{Path, PathBuf};

fn src() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// The top-level modules in the order lib.rs lists them.
fn modules_in_order() -> Vec<String> {
    let lib = std::fs::read_to_string(src().join("lib.rs")).unwrap();
    lib.lines().filter_map(|l| l.trim().strip_prefix("pub mod ")).map(|m| m.trim_end_matches(';').to_string()).collect()
}

fn rust_files(path: &Path, out: &mut Vec<PathBuf>) {
    if path.is_dir() {
        for entry in std::fs::read_dir(path).unwrap() {
            rust_files(&entry.unwrap().path(), out);
        }
    } else if path.is_file() && path.extension().is_some_and(|e| e == "rs") {
        out.push(path.to_path_buf());
    }
}

/// Every `crate::NAME` a file's code (not its comments) names.
fn crate_references(file: &Path) -> Vec<(usize, String)> {
    let text = std::fs::read_to_string(file).unwrap();
    let mut found = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let code = line.trim_start();
        if code.starts_with("//") {
            continue;
        }
        let mut rest = code;
        while let Some(at) = rest.find("crate::") {
            rest = &rest[at + "crate::".len()..];
            let name: String = rest.chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '_').collect();
            found.push((n + 1, name));
        }
    }
    found
}

#[test]
fn no_library_module_uses_a_module_listed_after_it() {
    let order = modules_in_order();
    assert!(order.len() >= 10 && order.contains(&"study".to_string()), "lib.rs lists {order:?}");
    let rank = |name: &str| order.iter().position(|m| m == name);
    let mut violations = Vec::new();
    for (own, module) in order.iter().enumerate() {
        let mut files = Vec::new();
        rust_files(&src().join(module), &mut files);
        rust_files(&src().join(format!("{module}.rs")), &mut files);
        assert!(!files.is_empty(), "no source for module `{module}`");
        for file in files {
            for (line, used) in crate_references(&file) {
                match rank(&used) {
                    Some(r) if r > own => {
                        violations.push(format!("{}:{line}: `{module}` uses `{used}`", file.display()))
                    }
                    Some(_) => {}
                    None => {
                        violations.push(format!("{}:{line}: `crate::{used}` is no module of lib.rs", file.display()))
                    }
                }
            }
        }
    }
    assert!(violations.is_empty(), "imports against the direction of use:\n{}", violations.join("\n"));
}

#[test]
fn the_command_line_only_parses_and_prints() {
    let mut files = Vec::new();
    rust_files(&src().join("cli"), &mut files);
    let offenders: Vec<String> = files
        .iter()
        .flat_map(|f| crate_references(f).into_iter().map(move |(line, used)| (f.clone(), line, used)))
        .filter(|(_, _, used)| used != "cli")
        .map(|(f, line, used)| format!("{}:{line}: crate::{used}", f.display()))
        .collect();
    assert!(offenders.is_empty(), "the binary names library modules as its own: {offenders:?}");
}
