//! A small Rust tokenizer: just enough to find module declarations, `use` trees,
//! attributes and paths. Comments (doc comments included) are dropped and string and
//! character literals become single tokens, so a `crate::x` inside a comment or a
//! string never counts as a reference.

/// What a token is; everything the checks do not look at is `Other`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Kind {
    /// An identifier or keyword (`r#type` is `type`).
    Ident(String),
    /// `::`
    PathSep,
    /// Any other single punctuation character.
    Punct(char),
    /// A string literal's raw contents, without quotes and unescaped only for `\"`.
    Str(String),
    /// Numbers, character literals, lifetimes.
    Other,
}

/// One token and the 1-based line it starts on.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Token {
    pub kind: Kind,
    pub line: usize,
}

impl Token {
    /// The identifier, if this token is one.
    pub fn ident(&self) -> Option<&str> {
        match &self.kind {
            Kind::Ident(s) => Some(s),
            _ => None,
        }
    }

    /// Whether this token is the punctuation character `c`.
    pub fn is(&self, c: char) -> bool {
        self.kind == Kind::Punct(c)
    }

    /// Whether this token is the identifier or keyword `word`.
    pub fn is_word(&self, word: &str) -> bool {
        self.ident() == Some(word)
    }
}

fn is_ident_start(c: char) -> bool {
    c == '_' || c.is_alphabetic()
}

fn is_ident_char(c: char) -> bool {
    c == '_' || c.is_alphanumeric()
}

/// Splits a source file into tokens.
pub fn tokenize(src: &str) -> Vec<Token> {
    let chars: Vec<char> = src.chars().collect();
    let mut lexer = Lexer {
        chars: &chars,
        pos: 0,
        line: 1,
        out: Vec::new(),
    };
    lexer.run();
    lexer.out
}

struct Lexer<'a> {
    chars: &'a [char],
    pos: usize,
    line: usize,
    out: Vec<Token>,
}

impl Lexer<'_> {
    fn peek(&self, ahead: usize) -> Option<char> {
        self.chars.get(self.pos + ahead).copied()
    }

    fn bump(&mut self) -> Option<char> {
        let c = self.peek(0)?;
        self.pos += 1;
        if c == '\n' {
            self.line += 1;
        }
        Some(c)
    }

    fn push(&mut self, kind: Kind, line: usize) {
        self.out.push(Token { kind, line });
    }

    fn run(&mut self) {
        while let Some(c) = self.peek(0) {
            let line = self.line;
            if c.is_whitespace() {
                self.bump();
            } else if c == '/' && self.peek(1) == Some('/') {
                while self.peek(0).is_some_and(|c| c != '\n') {
                    self.bump();
                }
            } else if c == '/' && self.peek(1) == Some('*') {
                self.block_comment();
            } else if c == '"' {
                self.bump();
                let s = self.quoted();
                self.push(Kind::Str(s), line);
            } else if c == '\'' {
                self.quote_or_lifetime();
                self.push(Kind::Other, line);
            } else if c.is_ascii_digit() {
                while self.peek(0).is_some_and(is_ident_char) {
                    self.bump();
                }
                self.push(Kind::Other, line);
            } else if is_ident_start(c) {
                self.word(line);
            } else if c == ':' && self.peek(1) == Some(':') {
                self.bump();
                self.bump();
                self.push(Kind::PathSep, line);
            } else {
                self.bump();
                self.push(Kind::Punct(c), line);
            }
        }
    }

    fn block_comment(&mut self) {
        self.bump();
        self.bump();
        let mut depth = 1;
        while depth > 0 {
            match (self.peek(0), self.peek(1)) {
                (Some('/'), Some('*')) => {
                    self.bump();
                    self.bump();
                    depth += 1;
                }
                (Some('*'), Some('/')) => {
                    self.bump();
                    self.bump();
                    depth -= 1;
                }
                (Some(_), _) => {
                    self.bump();
                }
                (None, _) => return,
            }
        }
    }

    /// The rest of a `"…"` literal after its opening quote.
    fn quoted(&mut self) -> String {
        let mut s = String::new();
        while let Some(c) = self.bump() {
            match c {
                '"' => break,
                '\\' => {
                    if let Some(e) = self.bump() {
                        if e != '"' {
                            s.push('\\');
                        }
                        s.push(e);
                    }
                }
                c => s.push(c),
            }
        }
        s
    }

    /// The rest of a raw literal `r##"…"##` from its first `#` or `"`.
    fn raw_quoted(&mut self) -> String {
        let mut hashes = 0;
        while self.peek(0) == Some('#') {
            self.bump();
            hashes += 1;
        }
        self.bump(); // the opening quote
        let mut s = String::new();
        while let Some(c) = self.bump() {
            if c == '"' && (0..hashes).all(|i| self.peek(i) == Some('#')) {
                for _ in 0..hashes {
                    self.bump();
                }
                break;
            }
            s.push(c);
        }
        s
    }

    /// A character literal (`'x'`, `'\n'`, `'\u{1F600}'`) or a lifetime (`'a`).
    fn quote_or_lifetime(&mut self) {
        self.bump();
        if self.peek(0) == Some('\\') {
            while let Some(c) = self.bump() {
                if c == '\\' {
                    self.bump();
                } else if c == '\'' {
                    return;
                }
            }
        } else if self.peek(1) == Some('\'') {
            self.bump();
            self.bump();
        } else {
            while self.peek(0).is_some_and(is_ident_char) {
                self.bump();
            }
        }
    }

    /// An identifier, or the prefix of a raw identifier or of a string literal.
    fn word(&mut self, line: usize) {
        let start = self.pos;
        while self.peek(0).is_some_and(is_ident_char) {
            self.bump();
        }
        let word: String = self.chars[start..self.pos].iter().collect();
        let next = self.peek(0);
        let raw_next = next == Some('"') || (next == Some('#') && self.raw_string_ahead());
        match word.as_str() {
            "r" | "br" | "cr" if raw_next => {
                let s = self.raw_quoted();
                self.push(Kind::Str(s), line);
            }
            "b" | "c" if next == Some('"') => {
                self.bump();
                let s = self.quoted();
                self.push(Kind::Str(s), line);
            }
            "b" if next == Some('\'') => {
                self.quote_or_lifetime();
                self.push(Kind::Other, line);
            }
            "r" if next == Some('#') && self.peek(1).is_some_and(is_ident_start) => {
                self.bump();
                let start = self.pos;
                while self.peek(0).is_some_and(is_ident_char) {
                    self.bump();
                }
                let ident = self.chars[start..self.pos].iter().collect();
                self.push(Kind::Ident(ident), line);
            }
            _ => self.push(Kind::Ident(word), line),
        }
    }

    /// Whether `#`s followed by `"` start at the current position.
    fn raw_string_ahead(&self) -> bool {
        let mut i = 0;
        while self.peek(i) == Some('#') {
            i += 1;
        }
        self.peek(i) == Some('"')
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn idents(src: &str) -> Vec<String> {
        tokenize(src)
            .into_iter()
            .filter_map(|t| t.ident().map(str::to_owned))
            .collect()
    }

    #[test]
    fn comments_and_literals_hide_paths() {
        let src = "// crate::a\n/* crate::b /* nested */ crate::c */ let s = \"crate::d\\\"\";\n\
                   let r = r#\"crate::e\"#; let c = '\"'; let l: &'a str = b\"x\"; r#type";
        assert_eq!(
            idents(src),
            ["let", "s", "let", "r", "let", "c", "let", "l", "str", "type"]
        );
    }

    #[test]
    fn lines_are_counted_through_comments_and_strings() {
        let toks = tokenize("a\n/* x\ny */ \"p\nq\" b\n'\\n' c");
        let lines: Vec<(String, usize)> = toks
            .iter()
            .filter_map(|t| t.ident().map(|i| (i.to_owned(), t.line)))
            .collect();
        assert_eq!(lines, [("a".into(), 1), ("b".into(), 4), ("c".into(), 5)]);
    }
}
