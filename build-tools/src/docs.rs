//! documentation/index.html: the model's own text plus a variable table read from the XML.

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

pub fn index_html(doc: &roxmltree::Document, fragment: &str, platforms: &str) -> String {
    let root = doc.root_element();
    let name = root.attribute("modelName").unwrap_or("FMU");
    let mut rows = String::new();
    for v in root
        .descendants()
        .filter(|n| n.has_tag_name("ScalarVariable"))
    {
        let typed = v.children().find(|c| c.is_element());
        let attr = |k: &str| typed.and_then(|t| t.attribute(k)).unwrap_or("");
        rows.push_str(&format!(
            "<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            escape(v.attribute("name").unwrap_or("")),
            typed.map(|t| t.tag_name().name()).unwrap_or(""),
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
<p>FMI 2.0 Co-Simulation, GUID <code>{guid}</code>. Binaries: {platforms}.</p>
{fragment}
<h2>Variables</h2>
<table><tr><th>name</th><th>type</th><th>causality</th><th>variability</th><th>start</th><th>unit</th><th>description</th></tr>
{rows}</table>
</body></html>
"#,
        description = escape(root.attribute("description").unwrap_or("")),
        guid = root.attribute("guid").unwrap_or(""),
    )
}
