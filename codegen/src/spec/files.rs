//! Spec files: reading a spec and the files it includes, and showing each
//! error in the file it is in.
//!
//! Every file is lexed by its own `TokenStream::from_str`, so under
//! proc-macro2's own lexer (outside a compiler, or forced in a file-based
//! macro) each span's line and column are positions in its file, and
//! `Span::file()` names the lexed text; recording that name per file is all
//! it takes to render an error in the right file.

use super::ast::{Item, Items, Spec};
use super::diagnostic::{Diagnostic, Diagnostics};
use proc_macro2::{Span, TokenStream};
use std::path::{Path, PathBuf};
use std::str::FromStr;
use vitrum_diagnostic::render;

/// The files of one spec: the file it was read from, then every file it
/// includes, in the order they were read.
#[derive(Clone, Debug, Default)]
pub struct SpecFiles {
    /// How the spec's own file is shown in errors.
    shown: String,
    files: Vec<SpecFile>,
}

#[derive(Clone, Debug)]
struct SpecFile {
    /// Where it was read.
    path: PathBuf,
    /// How errors name it: its include path joined to the shown directory of
    /// the file that includes it.
    shown: PathBuf,
    text: String,
    /// proc-macro2's name for the lexed text (`Span::file`), if it has tokens.
    lexed: Option<String>,
}

/// A spec whose files could not be read, parsed or lowered: its errors and
/// the files they point into.
#[derive(Clone, Debug)]
pub struct SpecErrors {
    /// The files read.
    pub files: SpecFiles,
    /// Every error.
    pub diagnostics: Diagnostics,
}

impl SpecErrors {
    /// Each error rendered as `file:line:col: error: message` with its source
    /// line and a caret (see [`Diagnostic::render`]), in the file it is in.
    pub fn each(&self) -> impl Iterator<Item = String> + '_ {
        self.diagnostics.iter().map(|d| self.files.render(d))
    }
}

impl std::fmt::Display for SpecErrors {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.each().try_for_each(|e| f.write_str(&e))
    }
}

impl std::error::Error for SpecErrors {}

impl SpecFiles {
    /// The paths of the files read, the spec's own first.
    pub fn paths(&self) -> impl Iterator<Item = &Path> {
        self.files.iter().map(|f| f.path.as_path())
    }

    /// `d` rendered in the file its span is in (an error without a place in
    /// any file, such as an unreadable spec, names the spec's own file).
    fn render(&self, d: &Diagnostic) -> String {
        let lexed = d.span.file();
        match self
            .files
            .iter()
            .find(|f| f.lexed.as_deref() == Some(&lexed))
        {
            Some(file) => d.render(&file.text, &file.shown.display().to_string()),
            None => format!("{}\n", render(&self.shown, &d.message, None)),
        }
    }

    /// Reads and lexes `path`; a failure is an error at `at`.
    fn read(
        &mut self,
        path: &Path,
        shown: PathBuf,
        at: Span,
        diags: &mut Diagnostics,
    ) -> Option<(TokenStream, usize)> {
        // The spec's own file, where its error is shown as this same path,
        // is not named twice; an included one is named at its `include`.
        let named = match self.files.is_empty() && path == shown {
            true => String::new(),
            false => format!(" `{}`", path.display()),
        };
        if path.to_str().is_none() {
            let message = format!(
                "the spec file{named} has a path that is not UTF-8, which the generated \
                 code cannot name for Cargo to rebuild it on a change: rename it"
            );
            diags.error(at, message);
            return None;
        }
        let text = match std::fs::read_to_string(path) {
            Ok(text) => text,
            Err(e) => {
                diags.error(at, format!("cannot read the spec file{named}: {e}"));
                return None;
            }
        };
        let lexed = TokenStream::from_str(&text);
        let span = match &lexed {
            Ok(tokens) => tokens.clone().into_iter().next().map(|t| t.span()),
            Err(e) => Some(e.span()),
        };
        self.files.push(SpecFile {
            path: path.to_owned(),
            shown,
            text,
            lexed: span.map(|s| s.file()),
        });
        match lexed {
            Ok(tokens) => Some((tokens, self.files.len() - 1)),
            Err(e) => {
                diags.error(e.span(), format!("cannot read the spec: {e}"));
                None
            }
        }
    }

    /// Parses the tokens of file `index` as `T`; an error at the end of the
    /// tokens (which syn places nowhere) is placed at the file's last token.
    fn parse<T: syn::parse::Parse>(
        &self,
        tokens: TokenStream,
        index: usize,
        diags: &mut Diagnostics,
    ) -> Option<T> {
        let last = tokens.clone().into_iter().last().map(|t| t.span());
        let lexed = self.files[index].lexed.as_deref();
        syn::parse2::<T>(tokens)
            .map_err(|errors| {
                for e in errors {
                    let span = match last {
                        Some(last) if lexed != Some(e.span().file().as_str()) => last,
                        _ => e.span(),
                    };
                    diags.error(span, e.to_string());
                }
            })
            .ok()
    }

    /// `items` with every `include` replaced by the items of its file (and
    /// theirs); `from` is the stack of files being read, the innermost last.
    fn expand(
        &mut self,
        items: Vec<Item>,
        from: &mut Vec<usize>,
        diags: &mut Diagnostics,
    ) -> Vec<Item> {
        let mut out = Vec::with_capacity(items.len());
        for item in items {
            let Item::Include(lit) = item else {
                out.push(item);
                continue;
            };
            let including = &self.files[*from.last().expect("a file is being read")];
            let dir = |p: &Path| p.parent().map(Path::to_owned).unwrap_or_default();
            let path = dir(&including.path).join(lit.value());
            let shown = dir(&including.shown).join(lit.value());
            let same = |a: &Path, b: &Path| match (a.canonicalize(), b.canonicalize()) {
                (Ok(a), Ok(b)) => a == b,
                _ => a == b,
            };
            if let Some(&cycle) = from.iter().find(|&&i| same(&self.files[i].path, &path)) {
                let message = format!(
                    "`{}` includes itself (through {})",
                    self.files[cycle].shown.display(),
                    from[from.iter().position(|&i| i == cycle).expect("on the stack")..]
                        .iter()
                        .map(|&i| format!("`{}`", self.files[i].shown.display()))
                        .chain(std::iter::once(format!(
                            "`{}`",
                            self.files[cycle].shown.display()
                        )))
                        .collect::<Vec<_>>()
                        .join(" → ")
                );
                diags.error(lit.span(), message);
                continue;
            }
            // Two parts may both include a common one (a diamond): its items
            // come in once, where it is first included.
            if self.files.iter().any(|f| same(&f.path, &path)) {
                continue;
            }
            let Some((tokens, index)) = self.read(&path, shown, lit.span(), diags) else {
                continue;
            };
            let Some(Items(included)) = self.parse::<Items>(tokens, index, diags) else {
                continue;
            };
            from.push(index);
            out.extend(self.expand(included, from, diags));
            from.pop();
        }
        out
    }
}

/// Reads the spec file at `path` (named `shown` in errors) and splices into
/// it the items of every file it includes, recursively. An included path is
/// relative to the directory of the file that includes it; a file already
/// included is not included again; a file that includes itself, directly or
/// not, is an error.
pub fn parse_file(path: &Path, shown: &str) -> Result<(Spec, SpecFiles), SpecErrors> {
    let mut files = SpecFiles {
        shown: shown.to_owned(),
        files: Vec::new(),
    };
    let mut diags = Diagnostics::new();
    let spec = files
        .read(path, PathBuf::from(shown), Span::call_site(), &mut diags)
        .and_then(|(tokens, index)| files.parse::<Spec>(tokens, index, &mut diags));
    let spec = spec.map(|mut spec| {
        let items = std::mem::take(&mut spec.items);
        spec.items = files.expand(items, &mut vec![0], &mut diags);
        spec
    });
    match spec {
        Some(spec) if diags.is_empty() => Ok((spec, files)),
        _ => Err(SpecErrors {
            files,
            diagnostics: diags,
        }),
    }
}
