//! The parser, table-driven: input → tree, input → error kind and span.

use analog::parser::{parse, ElementDecl, Statement, Value};

/// A compact rendering of one statement; also checks that every name's span covers its text.
fn show(src: &str, s: &Statement) -> String {
    let text = |sp: analog::span::Span| &src[sp.range()];
    match s {
        Statement::Title { text: t, .. } => format!("(title {:?})", t.node),
        Statement::Machine { name, .. } => {
            assert_eq!(text(name.span), name.node);
            format!("(machine {})", name.node)
        }
        Statement::Run { args, .. } => {
            let a: Vec<String> = args
                .iter()
                .map(|a| arg(a.key.as_ref().map(|k| k.node.as_str()), &a.value.node))
                .collect();
            format!("(run {})", a.join(" "))
        }
        Statement::Directive(d) => {
            assert_eq!(text(d.keyword.span), d.keyword.node);
            let a: Vec<String> = d
                .args
                .iter()
                .map(|a| arg(a.key.as_ref().map(|k| k.node.as_str()), &a.value.node))
                .collect();
            format!("({} {})", d.keyword.node, a.join(" "))
        }
        Statement::Element(ElementDecl {
            kind,
            id,
            label,
            args,
            inputs,
            span,
        }) => {
            assert_eq!(text(kind.span), kind.node);
            assert_eq!(text(id.span), id.node);
            assert!(span.start == kind.span.start && span.end <= src.len());
            let mut out = format!("({} {}", kind.node, id.node);
            if let Some(l) = label {
                assert_eq!(text(l.span), format!("\"{}\"", l.node));
                out += &format!(" {:?}", l.node);
            }
            for a in args {
                out += " ";
                out += &arg(a.key.as_ref().map(|k| k.node.as_str()), &a.value.node);
            }
            if !inputs.is_empty() {
                out += " <-";
                for i in inputs {
                    assert_eq!(text(i.source.span), i.source.node);
                    out += &format!(" {}", i.source.node);
                    if let Some(g) = &i.gain {
                        out += &format!("*{}", g.node);
                    }
                }
            }
            out + ")"
        }
    }
}

fn arg(key: Option<&str>, v: &Value) -> String {
    let v = match v {
        Value::Number(n) => n.to_string(),
        Value::Word(w) => w.clone(),
        Value::Text(t) => format!("{t:?}"),
        Value::List(l) => {
            let items: Vec<String> = l.iter().map(|n| n.node.to_string()).collect();
            format!("[{}]", items.join(" "))
        }
        Value::Param(p) => format!("${p}"),
        Value::Expr(_) => "<expr>".into(),
        Value::Exprs(l) => format!("[{} items]", l.len()),
    };
    match key {
        Some(k) => format!("{k}={v}"),
        None => v,
    }
}

fn tree(src: &str) -> String {
    let (patch, errors) = parse(src);
    assert!(errors.is_empty(), "{src:?}: unexpected errors {errors:?}");
    patch
        .statements
        .iter()
        .map(|s| show(src, s))
        .collect::<Vec<_>>()
        .join(" ")
}

/// The error kind and the text under its span.
fn error(src: &str) -> (String, String) {
    let (_, errors) = parse(src);
    assert_eq!(
        errors.len(),
        1,
        "{src:?}: expected one error, got {errors:?}"
    );
    let e = &errors[0];
    (e.code.to_string(), src[e.span.range()].to_string())
}

macro_rules! trees {
    ($($src:expr => $want:expr;)*) => {
        #[test]
        fn trees() {
            $( assert_eq!(tree($src), $want, "input {:?}", $src); )*
        }
    };
}

macro_rules! errors {
    ($($src:expr => $code:expr, $under:expr;)*) => {
        #[test]
        fn errors() {
            $( assert_eq!(error($src), ($code.to_string(), $under.to_string()), "input {:?}", $src); )*
        }
    };
}

trees! {
    "" => "";
    "# only a comment" => "";
    "   \t  " => "";
    "title \"Fig. 13\"" => "(title \"Fig. 13\")";
    "machine pace231r # the default" => "(machine pace231r)";
    "run time=6 dt=1e-4 method=rk4" => "(run time=6 dt=0.0001 method=rk4)";
    "integrator A06 ic=0 <- A22, Q06*10" => "(integrator A06 ic=0 <- A22 Q06*10)";
    "integrator A06 \"payload velocity\" ic=-12.5 <- A22 Q06*10" => "(integrator A06 \"payload velocity\" ic=-12.5 <- A22 Q06*10)";
    "summer A22 <- A06,Q03*10 , Q04" => "(summer A22 <- A06 Q03*10 Q04)";
    "pot Q15 0.0231 <- A22 \"k_c/100\"" => "(pot Q15 \"k_c/100\" 0.0231 <- A22)";
    "pot P03 1.0000 <- -REF" => "(pot P03 1 <- -REF)";
    "pot P04 .5 <- +REF" => "(pot P04 0.5 <- +REF)";
    "sine F01 amplitude=50 freq=4.775 phase=90" => "(sine F01 amplitude=50 freq=4.775 phase=90)";
    "record xdd_g <- A22 scale=-0.02 unit=g" => "(record xdd_g scale=-0.02 unit=g <- A22)";
    "record zdot <- A01 unit=in/s scale=2E-2" => "(record zdot unit=in/s scale=0.02 <- A01)";
    "record y_in <- A18 unit=\"in\"" => "(record y_in unit=\"in\" <- A18)";
    "inverter A23 <- A22\ninverter A24 <- A23" => "(inverter A23 <- A22) (inverter A24 <- A23)";
    "lead A20 tau=1 aux=A21 <- Q15*10" => "(lead A20 tau=1 aux=A21 <- Q15*10)";
    "dfg G01 x=[-100, 0 ,100] y=[0,50 100] <- A01" => "(dfg G01 x=[-100 0 100] y=[0 50 100] <- A01)";
    "modes ic=0.1 op=6 hold=1 op=2" => "(modes ic=0.1 op=6 hold=1 op=2)";
    "include \"lib/filters.patch\"" => "(include \"lib/filters.patch\")";
}

errors! {
    "summer A03 <- A01*4 $" => "unexpected-char", "$";
    "title \"unterminated" => "unterminated-string", "\"unterminated";
    "pot Q15 10x <- A22" => "bad-number", "10x";
    "pot Q15 1e999 <- A22" => "bad-number", "1e999";
    "pot Q15 0.5 <- A22*" => "syntax", "";
    "pot Q15 0.5 <- A22*ten" => "syntax", "ten";
    "summer A01 <- 10" => "syntax", "10";
    "integrator" => "syntax", "";
    "integrator 06 <- A22" => "syntax", "06";
    "= A01" => "syntax", "=";
    "title fig13" => "syntax", "fig13";
    "machine 231" => "syntax", "231";
    "run time 6" => "syntax", "6";
    "summer A01 <-" => "syntax", "";
    "summer A01 \"a\" \"b\" <- A02" => "syntax", "\"b\"";
    "summer A01 <- A02 <- A03" => "syntax", "<-";
    "machine pace231r extra" => "syntax", "extra";
    "dfg G01 x=[1, 2 <- A01" => "syntax", "<-";
    "dfg G01 x=[1, 2" => "syntax", "";
    "dfg G01 x=[1, \"a\"] <- A01" => "syntax", "\"a\"";
}

#[test]
fn every_bad_line_is_reported_with_its_line() {
    let src = "integrator A01 <- A02\nsummer A02 <- $\npot Q01 0.5 <- A01*\n# fine\ninverter A03 <- A02 &\n";
    let (patch, errors) = parse(src);
    assert_eq!(patch.statements.len(), 1);
    let file = analog::source::SourceFile::new("x.patch", src);
    let lines: Vec<usize> = errors
        .iter()
        .map(|e| file.line_col(e.span.start).0)
        .collect();
    assert_eq!(lines, vec![2, 3, 5]);
}

#[test]
fn spans_are_byte_offsets_into_the_whole_file() {
    let src = "title \"é\"\nsummer A02 <- A77\n";
    let (patch, _) = parse(src);
    let Statement::Element(d) = &patch.statements[1] else {
        panic!()
    };
    assert_eq!(&src[d.inputs[0].source.span.range()], "A77");
    let file = analog::source::SourceFile::new("x", src);
    assert_eq!(file.line_col(d.inputs[0].source.span.start), (2, 15));
}

#[test]
fn a_subcircuit_definition_collects_its_header_and_body() {
    let src = "subcircuit leadlag k hf=1 dc=0.5 <- u, v -> A3, A1\n  pot P1 $k <- u\n  summer A3 <- P1*10, v\nend\ninverter A01 <- +REF\n";
    let (patch, errors) = parse(src);
    assert!(errors.is_empty(), "{errors:?}");
    assert_eq!(patch.statements.len(), 1);
    let [def] = patch.definitions.as_slice() else {
        panic!("{:?}", patch.definitions)
    };
    assert_eq!(def.name.node, "leadlag");
    let params: Vec<(&str, Option<&Value>)> = def
        .params
        .iter()
        .map(|p| (p.name.node.as_str(), p.default.as_ref().map(|d| &d.node)))
        .collect();
    assert_eq!(
        params,
        [
            ("k", None),
            ("hf", Some(&Value::Number(1.0))),
            ("dc", Some(&Value::Number(0.5)))
        ]
    );
    let names = |v: &[analog::span::Spanned<String>]| -> Vec<String> {
        v.iter().map(|n| n.node.clone()).collect()
    };
    assert_eq!(names(&def.ports), ["u", "v"]);
    assert_eq!(names(&def.outputs), ["A3", "A1"]);
    let body: Vec<String> = def
        .body
        .iter()
        .map(|d| show(src, &Statement::Element(d.clone())))
        .collect();
    assert_eq!(body, ["(pot P1 $k <- u)", "(summer A3 <- P1*10 v)"]);
    assert_eq!(
        &src[def.span.range()],
        "subcircuit leadlag k hf=1 dc=0.5 <- u, v -> A3, A1"
    );
}

#[test]
fn subcircuit_header_errors() {
    for (src, under) in [
        ("subcircuit\n", ""),
        ("subcircuit 5 -> A1\nend\n", "5"),
        ("subcircuit s k <- u\nend\n", ""),
        ("subcircuit s k -> \nend\n", ""),
        ("subcircuit s <- u* -> A1\nend\n", "*"),
        ("end now\n", "now"),
        ("pot Q01 0.5 <- $k\n", "$k"),
        ("summer A01 <- Q01*$g\n", "$g"),
    ] {
        assert_eq!(
            error(src),
            ("syntax".to_string(), under.to_string()),
            "{src:?}"
        );
    }
    assert_eq!(error("pot Q01 $ <- +REF\n").0, "unexpected-char");
}
