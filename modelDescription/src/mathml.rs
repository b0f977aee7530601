//! A small TeX-like notation to MathML, so the documentation's equations are written readably
//! in the source and rendered natively by the browser (MathML Core: Chromium, Firefox,
//! Safari), offline, with no script and no CDN.
//!
//! Supported: letters (one `<mi>` each), numbers, operators, `_x` / `_{...}` subscripts and
//! `^x` / `^{...}` superscripts, `\dot{x}`, `\frac{a}{b}`, `\sqrt{x}`, `\bm{x}` (bold), `\rm{sin}`
//! (an upright word), Greek letters by name, `\mat{a & b \\ c & d}` (a bracketed matrix),
//! `\,` (thin space) and `\quad`. Anything else is a programming error: [`to_mathml`] returns
//! `Err` naming it, and the documentation tests render every equation.

/// Greek letters and symbols by their TeX name.
fn symbol(name: &str) -> Option<(&'static str, bool)> {
    // (text, is_operator)
    Some(match name {
        "alpha" => ("α", false),
        "beta" => ("β", false),
        "gamma" => ("γ", false),
        "delta" => ("δ", false),
        "zeta" => ("ζ", false),
        "eta" => ("η", false),
        "theta" => ("θ", false),
        "kappa" => ("κ", false),
        "mu" => ("μ", false),
        "nu" => ("ν", false),
        "xi" => ("ξ", false),
        "pi" => ("π", false),
        "sigma" => ("σ", false),
        "tau" => ("τ", false),
        "phi" => ("φ", false),
        "psi" => ("ψ", false),
        "omega" => ("ω", false),
        "Theta" => ("Θ", false),
        "chi" => ("χ", false),
        "Phi" => ("Φ", false),
        "Delta" => ("Δ", false),
        "cdot" => ("·", true),
        "times" => ("×", true),
        "otimes" => ("⊗", true),
        "le" => ("≤", true),
        "ge" => ("≥", true),
        "approx" => ("≈", true),
        "to" => ("→", true),
        "in" => ("∈", true),
        "infty" => ("∞", false),
        "pm" => ("±", true),
        _ => return None,
    })
}

struct Parser<'a> {
    s: &'a [u8],
    text: &'a str,
    i: usize,
}

fn esc(s: &str) -> String {
    crate::docs::html_escape(s)
}

impl<'a> Parser<'a> {
    fn peek(&self) -> Option<u8> {
        self.s.get(self.i).copied()
    }

    fn err(&self, what: &str) -> String {
        format!("math {:?} at {}: {what}", self.text, self.i)
    }

    /// A `{...}` group or a single atom, as one MathML element.
    fn argument(&mut self) -> Result<String, String> {
        self.skip_spaces();
        if self.peek() == Some(b'{') {
            // A word as subscript (ref, trim, path) is a label: one upright identifier.
            let word: String = self.text[self.i + 1..]
                .chars()
                .take_while(|c| c.is_ascii_alphabetic())
                .collect();
            if word.len() >= 3 && self.text[self.i + 1 + word.len()..].starts_with('}') {
                self.i += word.len() + 2;
                return Ok(format!("<mi>{word}</mi>"));
            }
            self.i += 1;
            let inner = self.sequence(Some(b'}'))?;
            self.i += 1;
            Ok(format!("<mrow>{inner}</mrow>"))
        } else {
            self.atom()?.ok_or_else(|| self.err("missing argument"))
        }
    }

    /// The raw text of a `{...}` group.
    fn raw_group(&mut self) -> Result<&'a str, String> {
        self.skip_spaces();
        if self.peek() != Some(b'{') {
            return Err(self.err("expected {"));
        }
        let start = self.i + 1;
        let mut depth = 1;
        for (k, c) in self.text[start..].char_indices() {
            match c {
                '{' => depth += 1,
                '}' => depth -= 1,
                _ => {}
            }
            if depth == 0 {
                self.i = start + k + 1;
                return Ok(&self.text[start..start + k]);
            }
        }
        Err(self.err("unclosed {"))
    }

    fn skip_spaces(&mut self) {
        while self.peek() == Some(b' ') {
            self.i += 1;
        }
    }

    fn command(&mut self) -> Result<String, String> {
        // after the backslash
        if let Some(width) = match self.peek() {
            Some(b',') => Some("0.17em"),
            Some(b';') => Some("0.28em"),
            _ => None,
        } {
            self.i += 1;
            return Ok(format!("<mspace width=\"{width}\"></mspace>"));
        }
        let start = self.i;
        while self.peek().is_some_and(|c| c.is_ascii_alphabetic()) {
            self.i += 1;
        }
        let name = &self.text[start..self.i];
        match name {
            "dot" => {
                // A combining dot above on the letter itself: Chromium draws an <mover> accent
                // only with a MATH font, the combining mark with any font.
                let save = self.i;
                let raw = self.raw_group()?;
                let (bold, inner) =
                    match raw.strip_prefix("\\bm{").and_then(|r| r.strip_suffix('}')) {
                        Some(inner) => (true, inner),
                        None => (false, raw),
                    };
                let letter = match inner.strip_prefix('\\') {
                    Some(name) => symbol(name)
                        .filter(|(_, op)| !op)
                        .map(|(t, _)| t.to_string()),
                    None if inner.chars().count() == 1 => Some(inner.to_string()),
                    None => None,
                };
                match letter {
                    Some(l) if bold => Ok(format!("<mi class=\"bold\">{l}\u{307}</mi>")),
                    Some(l) => Ok(format!("<mi class=\"dotted\">{l}\u{307}</mi>")),
                    None => {
                        self.i = save;
                        let a = self.argument()?;
                        Ok(format!("<mover accent=\"true\">{a}<mo>˙</mo></mover>"))
                    }
                }
            }
            "frac" => {
                let a = self.argument()?;
                let b = self.argument()?;
                Ok(format!("<mfrac>{a}{b}</mfrac>"))
            }
            "sqrt" => {
                let a = self.argument()?;
                Ok(format!("<msqrt>{a}</msqrt>"))
            }
            "bm" => {
                let raw = self.raw_group()?;
                let inner = to_mathml_inner(raw)?;
                Ok(format!("<mrow class=\"bold\">{inner}</mrow>"))
            }
            "rm" => {
                let raw = self.raw_group()?;
                Ok(format!("<mi mathvariant=\"normal\">{}</mi>", esc(raw)))
            }
            "quad" => Ok("<mspace width=\"1em\"></mspace>".into()),
            "mat" => {
                let raw = self.raw_group()?;
                let mut rows = String::new();
                for row in raw.split("\\\\") {
                    rows.push_str("<mtr>");
                    for cell in row.split('&') {
                        rows.push_str(&format!("<mtd>{}</mtd>", to_mathml_inner(cell.trim())?));
                    }
                    rows.push_str("</mtr>");
                }
                // Brackets as CSS borders: stretchy operators need an OpenType MATH font,
                // which a user's machine may lack.
                Ok(format!("<mtable class=\"bmat\">{rows}</mtable>"))
            }
            _ => match symbol(name) {
                Some((t, true)) => Ok(format!("<mo>{t}</mo>")),
                Some((t, false)) => Ok(format!("<mi>{t}</mi>")),
                None => Err(self.err(&format!("unknown command \\{name}"))),
            },
        }
    }

    /// One atom: a letter, a number, an operator, a command or a group; None at the end.
    fn atom(&mut self) -> Result<Option<String>, String> {
        self.skip_spaces();
        let Some(c) = self.peek() else {
            return Ok(None);
        };
        if c == b'\\' {
            self.i += 1;
            return self.command().map(Some);
        }
        if c == b'{' {
            return self.argument().map(Some);
        }
        if c.is_ascii_digit()
            || (c == b'.' && self.s.get(self.i + 1).is_some_and(u8::is_ascii_digit))
        {
            let start = self.i;
            while self.peek().is_some_and(|c| c.is_ascii_digit() || c == b'.') {
                self.i += 1;
            }
            return Ok(Some(format!("<mn>{}</mn>", &self.text[start..self.i])));
        }
        if c.is_ascii_alphabetic() {
            self.i += 1;
            return Ok(Some(format!("<mi>{}</mi>", c as char)));
        }
        if c == b'\'' {
            self.i += 1;
            return Ok(Some("<mo>′</mo>".into()));
        }
        if b"+-=()[]|,;:<>/!".contains(&c) {
            self.i += 1;
            let t =
                match c {
                    b'-' => "−".to_string(),
                    b'<' => "&lt;".to_string(),
                    b'>' => "&gt;".to_string(),
                    b'|' => return Ok(Some(
                        "<mo fence=\"false\" stretchy=\"false\" lspace=\"0\" rspace=\"0\">|</mo>"
                            .into(),
                    )),
                    c => (c as char).to_string(),
                };
            return Ok(Some(format!("<mo>{t}</mo>")));
        }
        // Multi-byte UTF-8 text passes as an identifier.
        if c >= 0x80 {
            let ch = self.text[self.i..].chars().next().expect("in bounds");
            self.i += ch.len_utf8();
            return Ok(Some(format!("<mi>{ch}</mi>")));
        }
        Err(self.err(&format!("unexpected {:?}", c as char)))
    }

    /// Atoms with their sub- and superscripts until `end` (not consumed) or the end of text.
    fn sequence(&mut self, end: Option<u8>) -> Result<String, String> {
        let mut out = String::new();
        loop {
            self.skip_spaces();
            match self.peek() {
                None if end.is_none() => break,
                None => return Err(self.err("unclosed {")),
                Some(c) if Some(c) == end => break,
                _ => {}
            }
            let Some(base) = self.atom()? else { break };
            let (mut sub, mut sup) = (None, None);
            loop {
                match self.peek() {
                    Some(b'_') if sub.is_none() => {
                        self.i += 1;
                        sub = Some(self.argument()?);
                    }
                    Some(b'^') if sup.is_none() => {
                        self.i += 1;
                        sup = Some(self.argument()?);
                    }
                    _ => break,
                }
            }
            out.push_str(&match (sub, sup) {
                (None, None) => base,
                (Some(b), None) => format!("<msub>{base}{b}</msub>"),
                (None, Some(p)) => format!("<msup>{base}{p}</msup>"),
                (Some(b), Some(p)) => format!("<msubsup>{base}{b}{p}</msubsup>"),
            });
        }
        Ok(out)
    }
}

fn to_mathml_inner(text: &str) -> Result<String, String> {
    let mut p = Parser {
        s: text.as_bytes(),
        text,
        i: 0,
    };
    let out = p.sequence(None)?;
    if p.i != text.len() {
        return Err(p.err("unbalanced }"));
    }
    Ok(out)
}

/// `text` in the notation above as a display `<math>` element.
pub fn to_mathml(text: &str) -> Result<String, String> {
    Ok(format!(
        "<math display=\"block\"><mrow>{}</mrow></math>",
        to_mathml_inner(text)?
    ))
}

/// `text` as an inline `<math>` element.
pub fn inline(text: &str) -> Result<String, String> {
    Ok(format!(
        "<math><mrow>{}</mrow></math>",
        to_mathml_inner(text)?
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_mathml() {
        assert_eq!(
            to_mathml("x_{g}^2 + \\dot{u}").unwrap(),
            "<math display=\"block\"><mrow><msubsup><mi>x</mi><mrow><mi>g</mi></mrow><mn>2</mn>\
             </msubsup><mo>+</mo><mi class=\"dotted\">u\u{307}</mi></mrow></math>"
        );
        assert!(to_mathml("\\frac{1}{2} \\phi")
            .unwrap()
            .contains("<mfrac><mrow><mn>1</mn></mrow><mrow><mn>2</mn></mrow></mfrac><mi>φ</mi>"));
        assert!(to_mathml("\\mat{a & b \\\\ c & d}").unwrap().contains(
            "<mtable class=\"bmat\"><mtr><mtd><mi>a</mi></mtd><mtd><mi>b</mi></mtd></mtr>"
        ));
        assert!(to_mathml("\\nosuch").is_err());
        assert!(to_mathml("x_{g").is_err());
    }
}
