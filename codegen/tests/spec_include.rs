//! `include "file";` in spec files: the included items are spliced in place
//! (the result is the model of the same spec written as one file), paths are
//! relative to the including file, and every error is shown in the file it
//! is in, at its line and column.

use std::path::Path;
use vitrum_codegen::{Compiled, compile_file, compile_str};

/// A one-joint arm: coordinates, inputs, parameters, a body.
const ARM: &str = "//! A one-joint arm.
coordinates q[1];
inputs u[1];
disturbance w[1] on velocity;
parameter g = 9.81, m = 1.5, l = 0.4;
gravity = -g * ez;
let S1 = rot_x(q[0]);
body link { mass: m, inertia: diag(1e-2, 2e-2, 3e-2), position: l * (S1 * ey), frame: S1 }
";

/// A constraint on the arm's body.
const LIMIT: &str = "parameter tau = 3.0;
constraint reach = abs(link.position[2]) + abs(q[0]) <= tau;
";

/// Writes `files` (path relative to a new directory, text) and returns the
/// directory, removed when dropped.
fn write(files: &[(&str, &str)]) -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("a temporary directory");
    for (path, text) in files {
        let path = dir.path().join(path);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, text).unwrap();
    }
    dir
}

fn compile(dir: &Path, root: &str) -> Result<Compiled, String> {
    compile_file(&dir.join(root), root).map_err(|e| e.to_string())
}

/// The arm with its limit, written as one spec.
fn one_file() -> Compiled {
    let src = format!("model Arm {{ {} {} }}", ARM.replace("//!", "//"), LIMIT);
    compile_str(&src).expect("the spec as one file compiles")
}

/// Every function of two compiled specs, at the same inputs: equal.
fn assert_same_model(a: &Compiled, b: &Compiled) {
    assert_eq!(a.model.params, b.model.params);
    assert_eq!(a.functions.functions.len(), b.functions.functions.len());
    let mut work = Vec::new();
    for (fa, fb) in a.functions.functions.iter().zip(&b.functions.functions) {
        assert_eq!((fa.name, fa.n_out()), (fb.name, fb.n_out()));
        let inputs: Vec<f64> = (0..fa.tape.n_inputs())
            .map(|i| 0.3 + 0.1 * i as f64)
            .collect();
        let (mut ya, mut yb) = (vec![0.0; fa.n_out()], vec![0.0; fb.n_out()]);
        fa.tape.eval(&inputs, &mut ya, &mut work);
        fb.tape.eval(&inputs, &mut yb, &mut work);
        assert_eq!(ya, yb, "{}", fa.name);
    }
}

#[test]
fn included_items_make_the_model_of_one_file() {
    let dir = write(&[
        (
            "arm.vitrum",
            "model Arm {\n    include \"parts/arm.vitrum\";\n    include \"limit.vitrum\";\n}\n",
        ),
        ("parts/arm.vitrum", ARM),
        // Relative to the including file's directory, which is the root's.
        ("limit.vitrum", LIMIT),
    ]);
    let included = compile(dir.path(), "arm.vitrum").unwrap_or_else(|e| panic!("{e}"));
    assert_same_model(&included, &one_file());
    assert_eq!(included.model.constraints.len(), 1);
    let files: Vec<_> = included
        .files
        .iter()
        .map(|f| f.strip_prefix(dir.path()).unwrap())
        .collect();
    assert_eq!(
        files,
        [
            Path::new("arm.vitrum"),
            Path::new("parts/arm.vitrum"),
            Path::new("limit.vitrum")
        ]
    );
    let rust = included.rust();
    for file in &included.files {
        assert!(
            rust.contains(&format!("include_str!({:?})", file.to_str().unwrap())),
            "{file:?}"
        );
    }
}

#[test]
fn an_included_path_is_relative_to_the_file_that_includes_it() {
    let dir = write(&[
        (
            "specs/arm.vitrum",
            "model Arm { include \"parts/all.vitrum\"; }",
        ),
        (
            "specs/parts/all.vitrum",
            "include \"arm.vitrum\";\ninclude \"../limit.vitrum\";\n",
        ),
        ("specs/parts/arm.vitrum", ARM),
        ("specs/limit.vitrum", LIMIT),
    ]);
    let c = compile(dir.path(), "specs/arm.vitrum").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((c.files.len(), c.model.constraints.len()), (4, 1));
}

#[test]
fn a_file_included_by_two_parts_comes_in_once() {
    let dir = write(&[
        (
            "arm.vitrum",
            "model Arm { include \"mechanics.vitrum\"; include \"limit.vitrum\"; }",
        ),
        ("mechanics.vitrum", "include \"parts/arm.vitrum\";"),
        (
            "limit.vitrum",
            &format!("include \"parts/arm.vitrum\";\n{LIMIT}"),
        ),
        ("parts/arm.vitrum", ARM),
    ]);
    let c = compile(dir.path(), "arm.vitrum").unwrap_or_else(|e| panic!("{e}"));
    assert_same_model(&c, &one_file());
    assert_eq!(c.files.len(), 4);
}

#[test]
fn an_error_in_an_included_file_is_shown_in_that_file() {
    let bad_limit = LIMIT.replace("link.position[2]", "link.place[2]");
    let dir = write(&[
        (
            "arm.vitrum",
            "model Arm {\n    include \"arm_parts.vitrum\";\n    include \"limit.vitrum\";\n}\n",
        ),
        ("arm_parts.vitrum", ARM),
        ("limit.vitrum", &bad_limit),
    ]);
    let error = compile(dir.path(), "arm.vitrum").unwrap_err();
    assert!(error.starts_with("limit.vitrum:2:29: error: "), "{error}");
    assert!(
        error.contains("2 | constraint reach = abs(link.place[2])"),
        "{error}"
    );
    assert_eq!(error.matches("error:").count(), 1, "{error}");
}

#[test]
fn a_syntax_error_at_the_end_of_an_included_file_is_placed_in_it() {
    let dir = write(&[
        (
            "arm.vitrum",
            "model Arm {\n    include \"arm_parts.vitrum\";\n}\n",
        ),
        ("arm_parts.vitrum", &format!("{ARM}parameter tau =")),
    ]);
    let error = compile(dir.path(), "arm.vitrum").unwrap_err();
    let last = ARM.lines().count() + 1;
    assert!(
        error.starts_with(&format!("arm_parts.vitrum:{last}:")),
        "{error}"
    );
}

#[test]
fn a_missing_included_file_is_an_error_at_its_include() {
    let dir = write(&[(
        "arm.vitrum",
        "model Arm {\n    include \"nowhere.vitrum\";\n}\n",
    )]);
    let error = compile(dir.path(), "arm.vitrum").unwrap_err();
    assert!(
        error.starts_with("arm.vitrum:2:13: error: cannot read the spec file"),
        "{error}"
    );
    assert!(error.contains("nowhere.vitrum"), "{error}");
    assert!(error.contains("^^^^^^^^^^^^^^^^"), "{error}");
}

#[test]
fn a_file_that_includes_itself_is_an_error() {
    let dir = write(&[
        ("arm.vitrum", "model Arm {\n    include \"a.vitrum\";\n}\n"),
        ("a.vitrum", "include \"b.vitrum\";\n"),
        ("b.vitrum", "parameter k = 1.0;\ninclude \"a.vitrum\";\n"),
    ]);
    let error = compile(dir.path(), "arm.vitrum").unwrap_err();
    assert!(
        error.starts_with("b.vitrum:2:9: error: `a.vitrum` includes itself"),
        "{error}"
    );
    assert!(
        error.contains("`a.vitrum` → `b.vitrum` → `a.vitrum`"),
        "{error}"
    );
}

#[test]
fn a_file_that_includes_the_spec_is_an_error() {
    let dir = write(&[
        (
            "arm.vitrum",
            "model Arm {\n    include \"parts.vitrum\";\n}\n",
        ),
        ("parts.vitrum", "include \"arm.vitrum\";\n"),
    ]);
    let error = compile(dir.path(), "arm.vitrum").unwrap_err();
    assert!(
        error.starts_with("parts.vitrum:1:9: error: `arm.vitrum` includes itself"),
        "{error}"
    );
    assert!(
        error.contains("`arm.vitrum` → `parts.vitrum` → `arm.vitrum`"),
        "{error}"
    );
}

#[test]
fn spec_text_cannot_include() {
    let src = "model Arm {\n    include \"arm.vitrum\";\n}";
    let errors = compile_str(src).expect_err("refused");
    let error = errors.render(src, "spec.vitrum");
    assert!(
        error.starts_with("spec.vitrum:2:13: error: `include` needs a spec read from a file"),
        "{error}"
    );
}

#[test]
fn an_unreadable_spec_file_is_named() {
    let dir = write(&[]);
    let error = compile(dir.path(), "absent.vitrum").unwrap_err();
    assert!(
        error.starts_with("absent.vitrum: error: cannot read the spec file"),
        "{error}"
    );
}

#[test]
fn the_spec_s_own_file_is_named_once() {
    let dir = write(&[]);
    let path = dir.path().join("absent.vitrum");
    let shown = path.display().to_string();
    let error = compile_file(&path, &shown).unwrap_err().to_string();
    assert!(
        error.starts_with(&format!("{shown}: error: cannot read the spec file: ")),
        "{error}"
    );
}

/// A path that is not UTF-8 cannot be named in the `include_str!` that
/// makes Cargo rebuild on a change, so it is refused rather than untracked.
#[cfg(unix)]
#[test]
fn a_spec_path_that_is_not_utf8_is_refused() {
    use std::os::unix::ffi::OsStrExt;
    let dir = write(&[]);
    let name = std::ffi::OsStr::from_bytes(b"arm\xff.vitrum");
    let path = dir.path().join(name);
    std::fs::write(&path, ARM).unwrap();
    let error = compile_file(&path, "arm.vitrum").unwrap_err().to_string();
    assert!(error.contains("not UTF-8"), "{error}");
}
