//! Inputs found while fuzzing the parsers (`fuzz/`, see `fuzz/README.md`) or while bounding
//! them: each must give an `Error`, quickly, never a panic, a stack overflow or a hang.

use pumaga_core::robot_file::{parse_robot_json, parse_robot_toml};
use pumaga_core::urdf::{parse_urdf, UrdfOptions, MAX_URDF_NESTING};
use pumaga_core::Error;
use std::time::{Duration, Instant};

/// Deeply nested XML overflowed the stack of the recursive XML deserializer (32 000 nested
/// `<link>` elements aborted `plan` with SIGABRT): the importer now refuses nesting beyond
/// `MAX_URDF_NESTING` with an error naming the line, before deserializing.
#[test]
fn deeply_nested_urdf_is_an_error_not_a_stack_overflow() {
    let n = 200_000;
    let text = format!(
        "<robot name=\"r\">\n{}{}</robot>",
        "<link name=\"a\">".repeat(n),
        "</link>".repeat(n)
    );
    let t = Instant::now();
    let e = parse_urdf(&text, None, None, &UrdfOptions::default()).unwrap_err();
    assert!(t.elapsed() < Duration::from_secs(2), "{:?}", t.elapsed());
    match e {
        Error::Urdf { element, message } => {
            assert_eq!(element, "robot");
            assert!(message.contains("nested more than 64 deep"), "{message}");
            assert!(message.contains("line 2"), "{message}");
        }
        other => panic!("{other:?}"),
    }
    // Nesting at the limit is not refused by the scan (the URDF is then judged on its
    // content: unknown elements inside a link are ignored or rejected by the deserializer).
    let k = MAX_URDF_NESTING - 1;
    let ok = format!(
        "<robot name=\"r\">{}{}</robot>",
        "<link name=\"a\">".repeat(k),
        "</link>".repeat(k)
    );
    if let Err(Error::Urdf { message, .. }) = parse_urdf(&ok, None, None, &UrdfOptions::default()) {
        assert!(!message.contains("nested more than"), "{message}");
    }
}

/// Comments, declarations, CDATA, self-closing tags and `>` inside attribute values do not
/// count as nesting: a real URDF with such decorations still imports.
#[test]
fn nesting_scan_ignores_comments_declarations_and_quoted_brackets() {
    let deco = format!(
        "<?xml version=\"1.0\"?>\n<!DOCTYPE robot>\n<!-- {} -->\n",
        "<a>".repeat(200)
    );
    let urdf = format!(
        "{deco}<robot name=\"r\"><link name=\"base\"/>\
         <link name=\"l1\"><visual name=\"x>y\"><geometry><box size=\"1 1 1\"/></geometry></visual></link>\
         <joint name=\"j1\" type=\"revolute\"><parent link=\"base\"/><child link=\"l1\"/>\
         <axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>\
         <link name=\"l2\"><collision><geometry><sphere radius=\"0.1\"/></geometry></collision></link>\
         <joint name=\"j2\" type=\"revolute\"><parent link=\"l1\"/><child link=\"l2\"/>\
         <origin xyz=\"0 0 1\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>\
         </robot>"
    );
    let m = parse_urdf(&urdf, None, None, &UrdfOptions::default()).unwrap();
    assert_eq!(m.dof(), 2);
}

/// Deep nesting in robot files (TOML arrays and inline tables, JSON arrays) is refused by
/// the parsers' own recursion limits, quickly.
#[test]
fn deeply_nested_robot_files_are_errors() {
    let n = 200_000;
    let t = Instant::now();
    let toml_arr = format!("name = {}{}\n", "[".repeat(n), "]".repeat(n));
    assert!(parse_robot_toml(&toml_arr, "deep.toml").is_err());
    let toml_tab = format!("name = {}1{}\n", "{a = ".repeat(20_000), "}".repeat(20_000));
    assert!(parse_robot_toml(&toml_tab, "deep.toml").is_err());
    let json = format!("{}{}", "[".repeat(n), "]".repeat(n));
    assert!(parse_robot_json(&json, "deep.json").is_err());
    assert!(t.elapsed() < Duration::from_secs(5), "{:?}", t.elapsed());
}
