//! Parsing spec tokens into the [`ast`](super::ast) with `syn`.

use super::ast::{ArrayDecl, Binding, Block, Constraint, Derivative, Field, Item, Items, Spec};
use super::diagnostic::Diagnostics;
use proc_macro2::TokenStream;
use std::str::FromStr;
use syn::parse::{Parse, ParseStream};
use syn::{BinOp, Expr, Ident, LitInt, Token, braced, bracketed, parenthesized};

mod kw {
    syn::custom_keyword!(model);
    syn::custom_keyword!(coordinates);
    syn::custom_keyword!(inputs);
    syn::custom_keyword!(disturbance);
    syn::custom_keyword!(on);
    syn::custom_keyword!(parameter);
    syn::custom_keyword!(body);
    syn::custom_keyword!(payload);
    syn::custom_keyword!(constraint);
    syn::custom_keyword!(gravity);
    syn::custom_keyword!(states);
    syn::custom_keyword!(der);
    syn::custom_keyword!(include);
}

/// Parses spec source text. Spans in the result (and in the errors) are
/// positions in `source`.
///
/// Inside a procedural macro, `proc_macro2` would lex with the compiler's
/// lexer, whose spans all point at the macro call; the caller of a file-based
/// macro must therefore run the front end under
/// `proc_macro2::fallback::force()` (see `vitrum-macros`).
pub fn parse_str(source: &str) -> Result<Spec, Diagnostics> {
    let mut diags = Diagnostics::new();
    match TokenStream::from_str(source) {
        Ok(tokens) => parse_tokens(tokens),
        Err(e) => {
            diags.error(e.span(), format!("cannot read the spec: {e}"));
            Err(diags)
        }
    }
}

/// Parses spec tokens (e.g. the body of an inline `model! { … }`).
pub fn parse_tokens(tokens: TokenStream) -> Result<Spec, Diagnostics> {
    syn::parse2::<Spec>(tokens).map_err(|e| {
        let mut diags = Diagnostics::new();
        diags.syn(e);
        diags
    })
}

impl Parse for Spec {
    fn parse(input: ParseStream) -> syn::Result<Self> {
        input.call(syn::Attribute::parse_inner)?;
        input.call(syn::Attribute::parse_outer)?;
        input
            .parse::<kw::model>()
            .map_err(|e| syn::Error::new(e.span(), "a spec starts with `model Name { … }`"))?;
        let name: Ident = input.parse()?;
        let content;
        braced!(content in input);
        let mut items = Vec::new();
        while !content.is_empty() {
            items.push(content.parse()?);
        }
        if !input.is_empty() {
            return Err(input.error("unexpected tokens after the model's closing brace"));
        }
        Ok(Spec { name, items })
    }
}

impl Parse for Items {
    fn parse(input: ParseStream) -> syn::Result<Self> {
        input.call(syn::Attribute::parse_inner)?;
        let mut items = Vec::new();
        while !input.is_empty() {
            items.push(input.parse()?);
        }
        Ok(Items(items))
    }
}

impl Parse for Item {
    fn parse(input: ParseStream) -> syn::Result<Self> {
        // Doc comments (`///`) on items are allowed and ignored.
        input.call(syn::Attribute::parse_outer)?;
        let look = input.lookahead1();
        let item = if look.peek(kw::coordinates) {
            input.parse::<kw::coordinates>()?;
            Item::Coordinates(input.parse()?)
        } else if look.peek(kw::inputs) {
            input.parse::<kw::inputs>()?;
            Item::Inputs(input.parse()?)
        } else if look.peek(kw::states) {
            input.parse::<kw::states>()?;
            Item::States(input.parse()?)
        } else if look.peek(kw::disturbance) {
            input.parse::<kw::disturbance>()?;
            let decl = input.parse()?;
            let target = if input.peek(kw::on) {
                input.parse::<kw::on>()?;
                Some(input.parse()?)
            } else {
                None
            };
            Item::Disturbance(decl, target)
        } else if look.peek(kw::parameter) {
            input.parse::<kw::parameter>()?;
            let mut params = vec![parse_parameter(input)?];
            while input.peek(Token![,]) {
                input.parse::<Token![,]>()?;
                params.push(parse_parameter(input)?);
            }
            Item::Parameter(params)
        } else if look.peek(Token![let]) {
            input.parse::<Token![let]>()?;
            let name = input.parse()?;
            input.parse::<Token![=]>()?;
            Item::Let(Binding {
                name,
                value: Some(input.parse()?),
            })
        } else if look.peek(kw::gravity) {
            input.parse::<kw::gravity>()?;
            input.parse::<Token![=]>()?;
            Item::Gravity(input.parse()?)
        } else if look.peek(kw::body) {
            input.parse::<kw::body>()?;
            let name = input.parse()?;
            Item::Body(parse_block(input, name, None)?)
        } else if look.peek(kw::payload) {
            input.parse::<kw::payload>()?;
            let name = input.parse()?;
            input.parse::<Token![:]>()?;
            let shape = Ident::new("box", input.parse::<Token![box]>()?.span);
            Item::Payload(parse_block(input, name, Some(shape))?)
        } else if look.peek(kw::constraint) {
            input.parse::<kw::constraint>()?;
            Item::Constraint(parse_constraint(input)?)
        } else if look.peek(kw::der) {
            Item::Der(parse_derivative(input)?)
        } else if look.peek(kw::include) {
            input.parse::<kw::include>()?;
            Item::Include(input.parse()?)
        } else {
            return Err(look.error());
        };
        if !matches!(item, Item::Body(_) | Item::Payload(_)) || input.peek(Token![;]) {
            input.parse::<Token![;]>()?;
        }
        Ok(item)
    }
}

impl Parse for ArrayDecl {
    fn parse(input: ParseStream) -> syn::Result<Self> {
        let name = input.parse()?;
        let content;
        bracketed!(content in input);
        let lit: LitInt = content.parse()?;
        let len = lit.base10_parse()?;
        if len == 0 {
            return Err(syn::Error::new(lit.span(), "the length must be at least 1"));
        }
        Ok(ArrayDecl {
            name,
            len,
            len_span: lit.span(),
        })
    }
}

fn parse_parameter(input: ParseStream) -> syn::Result<Binding> {
    let name = input.parse()?;
    let value = if input.peek(Token![=]) {
        input.parse::<Token![=]>()?;
        Some(input.parse()?)
    } else {
        None
    };
    Ok(Binding { name, value })
}

fn parse_block(input: ParseStream, name: Ident, shape: Option<Ident>) -> syn::Result<Block> {
    let content;
    let brace = braced!(content in input);
    let mut fields = Vec::new();
    while !content.is_empty() {
        let name = content.parse()?;
        content.parse::<Token![:]>()?;
        let value = content.parse()?;
        fields.push(Field { name, value });
        if content.is_empty() {
            break;
        }
        content.parse::<Token![,]>()?;
    }
    Ok(Block {
        name,
        shape,
        fields,
        close: brace.span.close(),
    })
}

fn parse_constraint(input: ParseStream) -> syn::Result<Constraint> {
    let name = input.parse()?;
    input.parse::<Token![=]>()?;
    let expr: Expr = input.parse()?;
    match expr {
        Expr::Binary(b) if matches!(b.op, BinOp::Le(_)) => Ok(Constraint {
            name,
            lhs: *b.left,
            rhs: *b.right,
        }),
        other => Err(syn::Error::new_spanned(
            other,
            "a constraint has the form `name = quantity <= bound`",
        )),
    }
}

fn parse_derivative(input: ParseStream) -> syn::Result<Derivative> {
    let der = input.parse::<kw::der>()?.span;
    let content;
    parenthesized!(content in input);
    let target = content.parse()?;
    input.parse::<Token![=]>()?;
    Ok(Derivative {
        der,
        target,
        value: input.parse()?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_every_item_kind() {
        let spec = parse_str(
            "/// doc\nmodel M { coordinates q[2]; inputs u[2]; disturbance w[2] on velocity;\n\
             parameter a = 1.0, b = 2.0; let c = a * q[0];\n\
             body b1 { mass: a, position: c * ez, }\n\
             payload p: box { density: b, x: 0.0..1.0 }\n\
             constraint k = abs(c) <= b; }",
        )
        .expect("parses");
        assert_eq!(spec.name, "M");
        assert_eq!(spec.items.len(), 8);
        let spec = parse_str(
            "model E { states x[2]; inputs u[1]; disturbance w[1];\n\
             der(x[0]) = x[1]; der(x[1]) = u[0] + w[0]; }",
        )
        .expect("parses");
        assert!(matches!(spec.items[0], Item::States(_)));
        assert!(matches!(spec.items[2], Item::Disturbance(_, None)));
        assert!(matches!(spec.items[3], Item::Der(_)));
    }

    #[test]
    fn syntax_error_points_at_its_line_and_column() {
        let src = "model M {\n  coordinates q[2];\n  parameter a = ;\n}";
        let err = parse_str(src).unwrap_err();
        let text = err.render(src, "m.vitrum");
        assert!(text.starts_with("m.vitrum:3:17: error:"), "{text}");
        assert!(text.contains("  parameter a = ;\n"), "{text}");
    }
}
