//! documentation/index.html: the model's own text plus a variable table read from the XML.

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

use crate::standard::Standard;

/// One variable of either version: FMI 2.0 wraps the typed element in a ScalarVariable, FMI 3.0
/// names the element by its type. (variable, typed element)
fn variables<'a>(
    doc: &'a roxmltree::Document,
    standard: Standard,
) -> Vec<(roxmltree::Node<'a, 'a>, roxmltree::Node<'a, 'a>)> {
    let model_variables = doc
        .root_element()
        .children()
        .find(|n| n.has_tag_name("ModelVariables"));
    let elements = model_variables
        .into_iter()
        .flat_map(|m| m.children())
        .filter(|n| n.is_element());
    match standard {
        Standard::Fmi2 => elements
            .filter_map(|v| Some((v, v.children().find(|c| c.is_element())?)))
            .collect(),
        Standard::Fmi3 => elements.map(|v| (v, v)).collect(),
    }
}

pub fn index_html(
    doc: &roxmltree::Document,
    standard: Standard,
    fragment: &str,
    platforms: &str,
) -> String {
    let root = doc.root_element();
    let name = root.attribute("modelName").unwrap_or("FMU");
    let mut rows = String::new();
    for (v, typed) in variables(doc, standard) {
        let attr = |k: &str| typed.attribute(k).unwrap_or("");
        rows.push_str(&format!(
            "<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            escape(v.attribute("name").unwrap_or("")),
            typed.tag_name().name(),
            v.attribute("causality").unwrap_or("local"),
            v.attribute("variability").unwrap_or("continuous"),
            escape(attr("start")),
            escape(attr("unit")),
            escape(v.attribute("description").unwrap_or("")),
        ));
    }
    format!(
        r#"<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{name}</title>
<style>body{{font-family:sans-serif;max-width:60em;margin:2em auto}}table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:.2em .5em}}pre{{background:#f6f6f6;padding:.5em}}</style>
</head><body>
<h1>{name}</h1>
<p>{description}</p>
<p>{label} {interfaces}, {token_name} <code>{guid}</code>. Binaries: {platforms}.</p>
{fragment}
<h2>Variables</h2>
<table><tr><th>name</th><th>type</th><th>causality</th><th>variability</th><th>start</th><th>unit</th><th>description</th></tr>
{rows}</table>
</body></html>
"#,
        description = escape(root.attribute("description").unwrap_or("")),
        guid = root
            .attribute("guid")
            .or(root.attribute("instantiationToken"))
            .unwrap_or(""),
        label = standard.label(),
        token_name = match standard {
            Standard::Fmi2 => "GUID",
            Standard::Fmi3 => "instantiation token",
        },
        interfaces = match (
            root.children().any(|n| n.has_tag_name("CoSimulation")),
            root.children().any(|n| n.has_tag_name("ModelExchange")),
        ) {
            (true, true) => "Co-Simulation and Model Exchange",
            (false, true) => "Model Exchange",
            _ => "Co-Simulation",
        },
    )
}
