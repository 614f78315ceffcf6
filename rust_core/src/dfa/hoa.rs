//! HOA v1 (the Hanoi Omega-Automata format, <https://adl.github.io/hoaf/>): writing a [`Dfa`] and
//! reading a user's deterministic automaton back into one.
//!
//! Written automata use state-based Büchi acceptance (`Acceptance: 1 Inf(0)`) with explicit edge
//! labels over a list of atomic propositions (the DFA's own, or a superset such as every region
//! of a scenario). Since the accepting state of a good-prefix DFA is absorbing, the Büchi
//! language of the written automaton is exactly the ω-language of the co-safe formula.
//!
//! Read automata must be deterministic (one initial state, pairwise disjoint labels on the
//! edges of each state) and use explicit labels and state-based acceptance (`Inf(0)` with one
//! set, `t` or `f`); an incomplete automaton is completed with a rejecting sink. Acceptance is
//! read with its Büchi meaning: a state accepts in the resulting DFA when every infinite run from
//! it is accepted (it cannot reach a cycle of non-accepting states), so the DFA accepts exactly
//! the good prefixes of the automaton's ω-language, as for formulas, and reaching acceptance
//! (what the verifier certifies) guarantees the Büchi condition whatever follows. Spot's
//! deterministic automata of co-safe formulas need not be terminal; they read correctly. A
//! language without any good prefix (`G F a`) is refused. The result is minimised and numbered
//! canonically, so an automaton with the language of a formula reads back as the very DFA of
//! that formula. Every error names the line of the offending item.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::sync::Arc;

use super::bdd::{Bdd, BddId, FALSE, TRUE};
use super::translate::{close_good_prefixes, Raw};
use super::{minimise, Dfa, DfaError, MAX_PROPS};

fn hoa_err(line: usize, message: impl Into<String>) -> DfaError {
    DfaError::Hoa {
        line,
        message: message.into(),
    }
}

fn quote(s: &str) -> String {
    format!("\"{}\"", s.replace('\\', "\\\\").replace('"', "\\\""))
}

impl Dfa {
    /// The automaton as HOA v1 text (see the module docs). `propositions`, when given, is the AP
    /// list (it must contain every proposition of the DFA; extra ones are unconstrained);
    /// `name` goes into the `name:` header.
    ///
    /// ```
    /// use skillweave_core::dfa::Dfa;
    /// let d = Dfa::parse("F a").unwrap();
    /// let text = d.to_hoa(None, Some("F a")).unwrap();
    /// assert!(text.starts_with("HOA: v1\n"));
    /// assert!(text.contains("AP: 1 \"a\""));
    /// let back = Dfa::from_hoa(&text, None).unwrap();
    /// assert_eq!(back.to_dot(), d.to_dot());
    /// ```
    pub fn to_hoa(
        &self,
        propositions: Option<&[String]>,
        name: Option<&str>,
    ) -> Result<String, DfaError> {
        let aps: Vec<String> = match propositions {
            None => self.props().to_vec(),
            Some(p) => {
                if let Some(missing) = self.props().iter().find(|q| !p.contains(q)) {
                    return Err(hoa_err(
                        0,
                        format!("proposition {missing:?} of the automaton is not in the AP list"),
                    ));
                }
                p.to_vec()
            }
        };
        // Bit i of a letter is self.props()[i]; HOA index of that proposition:
        let index: Vec<usize> = self
            .props()
            .iter()
            .map(|p| aps.iter().position(|a| a == p).expect("checked"))
            .collect();
        let mut s = String::from("HOA: v1\n");
        if let Some(n) = name {
            let _ = writeln!(s, "name: {}", quote(n));
        }
        let _ = writeln!(s, "States: {}", self.num_states());
        let _ = writeln!(s, "Start: {}", self.initial());
        let ap_list: Vec<String> = aps.iter().map(|a| quote(a)).collect();
        let _ = writeln!(s, "AP: {} {}", aps.len(), ap_list.join(" "));
        s.push_str("acc-name: Buchi\nAcceptance: 1 Inf(0)\n");
        s.push_str("properties: trans-labels explicit-labels state-acc deterministic");
        s.push_str(if self.is_pruned() {
            "\n"
        } else {
            " complete\n"
        });
        s.push_str("tool: \"skillweave\"\n--BODY--\n");
        for q in 0..self.num_states() {
            let acc = if self.is_accepting(q) { " {0}" } else { "" };
            let _ = writeln!(s, "State: {q}{acc}");
            for e in &self.edges[q] {
                let cubes: Vec<String> = e
                    .guard
                    .cubes()
                    .iter()
                    .map(|c| {
                        let mut lits = Vec::new();
                        for (bit, &i) in index.iter().enumerate() {
                            if c.positive >> bit & 1 == 1 {
                                lits.push(format!("{i}"));
                            } else if c.negative >> bit & 1 == 1 {
                                lits.push(format!("!{i}"));
                            }
                        }
                        if lits.is_empty() {
                            "t".to_string()
                        } else {
                            lits.join("&")
                        }
                    })
                    .collect();
                let label = match cubes.len() {
                    0 => continue,
                    1 => cubes[0].clone(),
                    _ => cubes
                        .iter()
                        .map(|c| format!("({c})"))
                        .collect::<Vec<_>>()
                        .join(" | "),
                };
                let _ = writeln!(s, "[{label}] {}", e.target);
            }
        }
        s.push_str("--END--\n");
        Ok(s)
    }

    /// Reads a deterministic HOA v1 automaton (see the module docs). With `known`, every
    /// atomic proposition must be one of those names.
    pub fn from_hoa(text: &str, known: Option<&[String]>) -> Result<Dfa, DfaError> {
        Parser::new(text)?.automaton(known)
    }

    /// A task's automaton: HOA text (recognised by its `HOA:` header) or a co-safe formula.
    pub fn from_task_text(text: &str, known: Option<&[String]>) -> Result<Dfa, DfaError> {
        if text.trim_start().starts_with("HOA:") {
            Dfa::from_hoa(text, known)
        } else {
            Dfa::parse(text)
        }
    }
}

/// The states of a complete deterministic Büchi automaton from which every infinite run is
/// accepting: those that cannot reach a cycle of non-accepting states. Reading a word into one of
/// them makes it a good prefix, so these are the accepting states of the good-prefix DFA.
fn universal_states(buchi: &[bool], edges: &[Vec<(usize, BddId)>]) -> Vec<bool> {
    let n = buchi.len();
    // Non-accepting states with an infinite path through non-accepting states only.
    let mut core: Vec<bool> = buchi.iter().map(|&b| !b).collect();
    loop {
        let mut changed = false;
        for q in 0..n {
            if core[q] && !edges[q].iter().any(|&(t, _)| core[t]) {
                core[q] = false;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    // Everything that can reach the core is not universal.
    let mut bad = core;
    loop {
        let mut changed = false;
        for q in 0..n {
            if !bad[q] && edges[q].iter().any(|&(t, _)| bad[t]) {
                bad[q] = true;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    bad.iter().map(|&b| !b).collect()
}

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    /// `name:` header item.
    Header(String),
    Int(usize),
    Str(String),
    /// An identifier (`t`, `f`, `Inf`, `Buchi`, ...).
    Ident(String),
    /// `@alias`.
    Alias(String),
    Punct(char),
    /// `--BODY--`, `--END--`, `--ABORT--`.
    Marker(String),
}

struct Parser {
    toks: Vec<(Tok, usize)>,
    pos: usize,
    last_line: usize,
}

fn tokenize(text: &str) -> Result<Vec<(Tok, usize)>, DfaError> {
    let chars: Vec<char> = text.chars().collect();
    let mut out = Vec::new();
    let (mut i, mut line) = (0usize, 1usize);
    while i < chars.len() {
        let c = chars[i];
        if c == '\n' {
            line += 1;
            i += 1;
        } else if c.is_whitespace() {
            i += 1;
        } else if c == '/' && chars.get(i + 1) == Some(&'*') {
            let start = line;
            i += 2;
            loop {
                match chars.get(i) {
                    None => return Err(hoa_err(start, "unterminated comment")),
                    Some('*') if chars.get(i + 1) == Some(&'/') => {
                        i += 2;
                        break;
                    }
                    Some('\n') => line += 1,
                    _ => {}
                }
                i += 1;
            }
        } else if c == '"' {
            let start = line;
            let mut s = String::new();
            i += 1;
            loop {
                match chars.get(i) {
                    None => return Err(hoa_err(start, "unterminated string")),
                    Some('"') => break,
                    Some('\\') => {
                        if let Some(&n) = chars.get(i + 1) {
                            s.push(n);
                            i += 1;
                        }
                    }
                    Some(&ch) => {
                        if ch == '\n' {
                            line += 1;
                        }
                        s.push(ch);
                    }
                }
                i += 1;
            }
            i += 1;
            out.push((Tok::Str(s), start));
        } else if c.is_ascii_digit() {
            let j = (i..chars.len())
                .find(|&k| !chars[k].is_ascii_digit())
                .unwrap_or(chars.len());
            let digits: String = chars[i..j].iter().collect();
            let n = digits
                .parse::<usize>()
                .map_err(|_| hoa_err(line, format!("integer {digits} is too large")))?;
            out.push((Tok::Int(n), line));
            i = j;
        } else if c == '-' && chars.get(i + 1) == Some(&'-') {
            let j = (i + 2..chars.len())
                .find(|&k| !(chars[k].is_ascii_alphabetic() || chars[k] == '-'))
                .unwrap_or(chars.len());
            let m: String = chars[i..j].iter().collect();
            if !matches!(m.as_str(), "--BODY--" | "--END--" | "--ABORT--") {
                return Err(hoa_err(line, format!("unknown marker {m:?}")));
            }
            out.push((Tok::Marker(m), line));
            i = j;
        } else if c.is_alphabetic() || c == '_' || c == '@' {
            let j = (i + 1..chars.len())
                .find(|&k| !(chars[k].is_alphanumeric() || chars[k] == '_' || chars[k] == '-'))
                .unwrap_or(chars.len());
            let word: String = chars[i..j].iter().collect();
            if c == '@' {
                out.push((Tok::Alias(word[1..].to_string()), line));
                i = j;
            } else if chars.get(j) == Some(&':') {
                out.push((Tok::Header(word), line));
                i = j + 1;
            } else {
                out.push((Tok::Ident(word), line));
                i = j;
            }
        } else if "[]{}()!&|".contains(c) {
            out.push((Tok::Punct(c), line));
            i += 1;
        } else {
            return Err(hoa_err(line, format!("unexpected character {c:?}")));
        }
    }
    Ok(out)
}

fn describe(t: &Tok) -> String {
    match t {
        Tok::Header(h) => format!("`{h}:`"),
        Tok::Int(n) => format!("`{n}`"),
        Tok::Str(s) => format!("{s:?}"),
        Tok::Ident(s) => format!("`{s}`"),
        Tok::Alias(a) => format!("`@{a}`"),
        Tok::Punct(c) => format!("`{c}`"),
        Tok::Marker(m) => format!("`{m}`"),
    }
}

/// One parsed edge: its label and target, with the line it was on.
struct RawEdge {
    label: BddId,
    target: usize,
    line: usize,
}

impl Parser {
    fn new(text: &str) -> Result<Self, DfaError> {
        Ok(Parser {
            toks: tokenize(text)?,
            pos: 0,
            last_line: text.lines().count().max(1),
        })
    }

    fn peek(&self) -> Option<&Tok> {
        self.toks.get(self.pos).map(|(t, _)| t)
    }

    fn line(&self) -> usize {
        self.toks.get(self.pos).map_or(self.last_line, |(_, l)| *l)
    }

    fn next(&mut self) -> Option<Tok> {
        let t = self.toks.get(self.pos).map(|(t, _)| t.clone());
        self.pos += 1;
        t
    }

    fn unexpected(&self, wanted: &str) -> DfaError {
        match self.peek() {
            Some(t) => hoa_err(
                self.line(),
                format!("expected {wanted}, found {}", describe(t)),
            ),
            None => hoa_err(
                self.line(),
                format!("expected {wanted}, found the end of the file"),
            ),
        }
    }

    fn int(&mut self, what: &str) -> Result<usize, DfaError> {
        match self.peek() {
            Some(Tok::Int(n)) => {
                let n = *n;
                self.pos += 1;
                Ok(n)
            }
            _ => Err(self.unexpected(what)),
        }
    }

    fn punct(&mut self, c: char) -> Result<(), DfaError> {
        if self.peek() == Some(&Tok::Punct(c)) {
            self.pos += 1;
            Ok(())
        } else {
            Err(self.unexpected(&format!("`{c}`")))
        }
    }

    /// Skips the values of an ignored header item.
    fn skip_values(&mut self) {
        while let Some(t) = self.peek() {
            if matches!(t, Tok::Header(_) | Tok::Marker(_)) {
                break;
            }
            self.pos += 1;
        }
    }

    fn automaton(mut self, known: Option<&[String]>) -> Result<Dfa, DfaError> {
        match (self.next(), self.next()) {
            (Some(Tok::Header(h)), Some(Tok::Ident(v))) if h == "HOA" && v == "v1" => {}
            _ => return Err(hoa_err(1, "the file must start with `HOA: v1`")),
        }
        let mut states: Option<usize> = None;
        let mut start: Option<(usize, usize)> = None;
        let mut aps: Option<(Vec<String>, usize)> = None;
        // Some(None): Büchi over the states marked {0}; Some(Some(b)): every state accepts (`t`)
        // or none does (`f`).
        let mut acceptance: Option<Option<bool>> = None;
        loop {
            let line = self.line();
            match self.next() {
                Some(Tok::Marker(m)) if m == "--BODY--" => break,
                Some(Tok::Header(h)) => match h.as_str() {
                    "States" => states = Some(self.int("a state count")?),
                    "Start" => {
                        let s = self.int("an initial state")?;
                        if self.peek() == Some(&Tok::Punct('&')) {
                            return Err(hoa_err(
                                line,
                                "a conjunction of initial states (alternating automaton) is not \
                                 deterministic",
                            ));
                        }
                        if start.is_some() {
                            return Err(hoa_err(
                                line,
                                "a second `Start:`: an automaton with several initial states is \
                                 not deterministic",
                            ));
                        }
                        start = Some((s, line));
                    }
                    "AP" => {
                        let n = self.int("the number of atomic propositions")?;
                        let mut names = Vec::with_capacity(n.min(MAX_PROPS + 1));
                        while let Some(Tok::Str(s)) = self.peek() {
                            names.push(s.clone());
                            self.pos += 1;
                        }
                        if names.len() != n {
                            return Err(hoa_err(
                                line,
                                format!("`AP: {n}` lists {} propositions", names.len()),
                            ));
                        }
                        if n > MAX_PROPS {
                            return Err(DfaError::TooManyPropositions {
                                count: n,
                                limit: MAX_PROPS,
                                what: "in the AP list",
                            });
                        }
                        let unique: BTreeSet<&String> = names.iter().collect();
                        if unique.len() != names.len() {
                            return Err(hoa_err(line, "a proposition is listed twice in `AP:`"));
                        }
                        if let Some(k) = known {
                            if let Some(bad) = names.iter().find(|a| !k.contains(a)) {
                                return Err(hoa_err(
                                    line,
                                    format!(
                                        "proposition {bad:?} is not a region of the scenario \
                                         (known: {})",
                                        k.join(", ")
                                    ),
                                ));
                            }
                        }
                        aps = Some((names, line));
                    }
                    "Acceptance" => {
                        let sets = self.int("the number of acceptance sets")?;
                        let mut cond = Vec::new();
                        while let Some(t) = self.peek() {
                            if matches!(t, Tok::Header(_) | Tok::Marker(_)) {
                                break;
                            }
                            cond.push(describe(t).trim_matches('`').to_string());
                            self.pos += 1;
                        }
                        let c = cond.join("");
                        acceptance = match (sets, c.as_str()) {
                            (1, "Inf(0)") => Some(None),
                            (0, "t") => Some(Some(true)),
                            (0, "f") => Some(Some(false)),
                            _ => None,
                        };
                        if acceptance.is_none() {
                            return Err(hoa_err(
                                line,
                                format!(
                                    "acceptance `{sets} {c}` is not supported: use state-based \
                                     Büchi `1 Inf(0)` (or `0 t` / `0 f`)"
                                ),
                            ));
                        }
                    }
                    "Alias" => {
                        return Err(hoa_err(line, "aliases (`Alias:`) are not supported"));
                    }
                    "HOA" => return Err(hoa_err(line, "a second `HOA:` header")),
                    _ => self.skip_values(),
                },
                Some(t) => {
                    return Err(hoa_err(
                        line,
                        format!(
                            "expected a header item or `--BODY--`, found {}",
                            describe(&t)
                        ),
                    ))
                }
                None => return Err(hoa_err(line, "missing `--BODY--`")),
            }
        }
        let (aps, _) = aps.unwrap_or((Vec::new(), 0));
        let Some(acceptance) = acceptance else {
            return Err(hoa_err(1, "missing `Acceptance:` header"));
        };
        let (initial, start_line) = start.ok_or_else(|| hoa_err(1, "missing `Start:` header"))?;
        // Letter bit i = i-th proposition in name order (as for formula DFAs).
        let mut sorted = aps.clone();
        sorted.sort();
        let var_of: Vec<u32> = aps
            .iter()
            .map(|a| sorted.iter().position(|s| s == a).expect("same names") as u32)
            .collect();

        let mut bdd = Bdd::new();
        let mut accepting: BTreeMap<usize, bool> = BTreeMap::new();
        let mut bodies: BTreeMap<usize, (Vec<RawEdge>, usize)> = BTreeMap::new();
        let mut current: Option<usize> = None;
        loop {
            let line = self.line();
            match self.next() {
                Some(Tok::Marker(m)) if m == "--END--" => break,
                Some(Tok::Marker(m)) if m == "--ABORT--" => {
                    return Err(hoa_err(line, "the automaton was aborted (`--ABORT--`)"))
                }
                Some(Tok::Header(h)) if h == "State" => {
                    if self.peek() == Some(&Tok::Punct('[')) {
                        return Err(hoa_err(
                            line,
                            "state labels are not supported: label the edges explicitly",
                        ));
                    }
                    let q = self.int("a state number")?;
                    if let Some(Tok::Str(_)) = self.peek() {
                        self.pos += 1;
                    }
                    let acc = if self.peek() == Some(&Tok::Punct('{')) {
                        self.acc_sets()?
                    } else {
                        false
                    };
                    if bodies.contains_key(&q) {
                        return Err(hoa_err(line, format!("state {q} is defined twice")));
                    }
                    accepting.insert(q, acc);
                    bodies.insert(q, (Vec::new(), line));
                    current = Some(q);
                }
                Some(Tok::Punct('[')) => {
                    let q = current.ok_or_else(|| hoa_err(line, "an edge before any `State:`"))?;
                    let label = self.label(&mut bdd, &var_of)?;
                    self.punct(']')?;
                    let target = self.int("a target state")?;
                    if self.peek() == Some(&Tok::Punct('&')) {
                        return Err(hoa_err(
                            line,
                            "a conjunction of targets (alternating automaton) is not deterministic",
                        ));
                    }
                    if self.peek() == Some(&Tok::Punct('{')) {
                        return Err(hoa_err(
                            line,
                            "transition-based acceptance is not supported: mark accepting states \
                             (`State: n {0}`)",
                        ));
                    }
                    bodies.get_mut(&q).expect("current state").0.push(RawEdge {
                        label,
                        target,
                        line,
                    });
                }
                Some(Tok::Int(_)) => {
                    return Err(hoa_err(
                        line,
                        "implicit (unlabelled) edges are not supported: write `[label] target`",
                    ))
                }
                Some(t) => {
                    return Err(hoa_err(
                        line,
                        format!(
                            "expected `State:`, an edge or `--END--`, found {}",
                            describe(&t)
                        ),
                    ))
                }
                None => return Err(hoa_err(line, "missing `--END--`")),
            }
        }
        let n = match states {
            Some(n) => n,
            None => bodies.keys().next_back().map_or(0, |m| m + 1),
        };
        if let Some((&q, (_, line))) = bodies.iter().find(|(&q, _)| q >= n) {
            return Err(hoa_err(
                *line,
                format!("state {q} is out of range (`States: {n}`)"),
            ));
        }
        if initial >= n {
            return Err(hoa_err(
                start_line,
                format!("initial state {initial} is out of range (`States: {n}`)"),
            ));
        }
        // Determinism and targets; completion with a sink.
        let sink = n;
        let mut needs_sink = false;
        let mut edges: Vec<Vec<(usize, BddId)>> = vec![Vec::new(); n + 1];
        for (q, out) in edges.iter_mut().enumerate().take(n) {
            let empty = (Vec::new(), 0);
            let (es, _) = bodies.get(&q).unwrap_or(&empty);
            let mut covered = FALSE;
            for (k, e) in es.iter().enumerate() {
                if e.target >= n {
                    return Err(hoa_err(
                        e.line,
                        format!("target state {} is out of range (`States: {n}`)", e.target),
                    ));
                }
                for prev in &es[..k] {
                    let both = bdd.and(prev.label, e.label);
                    if both != FALSE {
                        let letter = bdd.min_letter(both).unwrap_or(0);
                        let names: Vec<&str> = (0..sorted.len())
                            .filter(|&b| letter >> b & 1 == 1)
                            .map(|b| sorted[b].as_str())
                            .collect();
                        return Err(hoa_err(
                            e.line,
                            format!(
                                "state {q} is not deterministic: this edge and the one on line {} \
                                 both take the letter {{{}}}",
                                prev.line,
                                names.join(", ")
                            ),
                        ));
                    }
                }
                if e.label != FALSE {
                    out.push((e.target, e.label));
                }
                covered = bdd.or(covered, e.label);
            }
            let rest = bdd.and_not(TRUE, covered);
            if rest != FALSE {
                needs_sink = true;
                out.push((sink, rest));
            }
        }
        let mut buchi: Vec<bool> = (0..n)
            .map(|q| acceptance.unwrap_or_else(|| accepting.get(&q).copied().unwrap_or(false)))
            .collect();
        if needs_sink {
            edges[sink] = vec![(sink, TRUE)];
            buchi.push(false);
        } else {
            edges.pop();
        }
        let good = universal_states(&buchi, &edges);
        if buchi.iter().any(|&b| b) && !good.iter().any(|&g| g) {
            let q = buchi.iter().position(|&b| b).expect("some accepting state");
            return Err(hoa_err(
                bodies.get(&q).map_or(0, |b| b.1),
                "no finite prefix guarantees acceptance (the language is not co-safe, e.g.                  `G F a`): there is nothing to reach, so nothing could be certified",
            ));
        }
        let mut raw = Raw {
            bdd,
            initial,
            accepting: good,
            edges,
        };
        close_good_prefixes(&mut raw);
        let props: Arc<[String]> = sorted.into();
        Ok(minimise::minimise(raw, props))
    }

    fn acc_sets(&mut self) -> Result<bool, DfaError> {
        self.punct('{')?;
        let mut acc = false;
        while let Some(Tok::Int(k)) = self.peek() {
            if *k != 0 {
                return Err(hoa_err(
                    self.line(),
                    format!("acceptance set {k} does not exist (one set, 0)"),
                ));
            }
            acc = true;
            self.pos += 1;
        }
        self.punct('}')?;
        Ok(acc)
    }

    /// `label := conj ('|' conj)*`, `conj := atom ('&' atom)*`,
    /// `atom := 't' | 'f' | int | '!' atom | '(' label ')'`.
    fn label(&mut self, bdd: &mut Bdd, var_of: &[u32]) -> Result<BddId, DfaError> {
        let mut acc = self.conj(bdd, var_of)?;
        while self.peek() == Some(&Tok::Punct('|')) {
            self.pos += 1;
            let b = self.conj(bdd, var_of)?;
            acc = bdd.or(acc, b);
        }
        Ok(acc)
    }

    fn conj(&mut self, bdd: &mut Bdd, var_of: &[u32]) -> Result<BddId, DfaError> {
        let mut acc = self.atom(bdd, var_of)?;
        while self.peek() == Some(&Tok::Punct('&')) {
            self.pos += 1;
            let b = self.atom(bdd, var_of)?;
            acc = bdd.and(acc, b);
        }
        Ok(acc)
    }

    fn atom(&mut self, bdd: &mut Bdd, var_of: &[u32]) -> Result<BddId, DfaError> {
        let line = self.line();
        match self.next() {
            Some(Tok::Ident(t)) if t == "t" => Ok(TRUE),
            Some(Tok::Ident(f)) if f == "f" => Ok(FALSE),
            Some(Tok::Int(i)) => {
                let v = *var_of.get(i).ok_or_else(|| {
                    hoa_err(
                        line,
                        format!(
                            "proposition index {i} is out of range (`AP:` lists {})",
                            var_of.len()
                        ),
                    )
                })?;
                Ok(bdd.cube(1 << v, 1 << v))
            }
            Some(Tok::Punct('!')) => {
                let a = self.atom(bdd, var_of)?;
                Ok(bdd.and_not(TRUE, a))
            }
            Some(Tok::Punct('(')) => {
                let a = self.label(bdd, var_of)?;
                self.punct(')')?;
                Ok(a)
            }
            Some(Tok::Alias(a)) => Err(hoa_err(line, format!("alias @{a} is not supported"))),
            _ => {
                self.pos -= 1;
                Err(self.unexpected("a label (`t`, `f`, a proposition index, `!`, `(`)"))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line_of(e: DfaError) -> (usize, String) {
        match e {
            DfaError::Hoa { line, message } => (line, message),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn round_trip_gives_the_same_dfa() {
        for f in [
            "F a",
            "a U b",
            "F (a & X b)",
            "F l1 & (!(l4 | l5) U l1)",
            "false",
            "true",
            "!o U (a & F b)",
        ] {
            let d = Dfa::parse(f).unwrap();
            let text = d.to_hoa(None, Some(f)).unwrap();
            let back = Dfa::from_hoa(&text, None).unwrap();
            assert_eq!(back.to_dot(), d.to_dot(), "{f}\n{text}");
            assert_eq!(back.props(), d.props());
        }
    }

    #[test]
    fn extra_propositions_and_reordered_aps() {
        let d = Dfa::parse("!b U a").unwrap();
        let aps: Vec<String> = ["z", "b", "a"].iter().map(|s| s.to_string()).collect();
        let text = d.to_hoa(Some(&aps), None).unwrap();
        assert!(text.contains("AP: 3 \"z\" \"b\" \"a\""), "{text}");
        let back = Dfa::from_hoa(&text, Some(&aps)).unwrap();
        assert_eq!(back.props(), ["a", "b", "z"]);
        // Same language over the extra proposition: z is unconstrained.
        for word in [vec![0b001u64], vec![0b100, 0b001], vec![0b010, 0b001]] {
            let strip: Vec<u64> = word.iter().map(|l| l & 0b011).collect();
            assert_eq!(back.accepts(&word), d.accepts(&strip), "{word:?}");
        }
        assert!(d.to_hoa(Some(&aps[..1]), None).is_err());
    }

    #[test]
    fn incomplete_automaton_gets_a_sink_and_spot_style_input_parses() {
        // Spot's output for `F a & (!b U a)` (AP order b, a; initial state 1; no sink).
        let text = "HOA: v1\nStates: 3\nStart: 1\nAP: 2 \"b\" \"a\"\nacc-name: Buchi\n\
                    Acceptance: 1 Inf(0)\nproperties: trans-labels explicit-labels state-acc\n\
                    --BODY--\nState: 0 {0}\n[t] 0\nState: 1\n[1] 0\n[!0&!1] 1\n[0&!1] 2\n\
                    State: 2\n[t] 2\n--END--\n";
        let d = Dfa::from_hoa(text, None).unwrap();
        assert_eq!(d.to_dot(), Dfa::parse("F a & (!b U a)").unwrap().to_dot());
        // Drop the sink state's edge: completed again.
        let partial = text.replace("[0&!1] 2\n", "");
        let d2 = Dfa::from_hoa(&partial, None).unwrap();
        assert_eq!(d2.to_dot(), d.to_dot());
    }

    #[test]
    fn errors_name_the_line() {
        let ok = Dfa::parse("a U b").unwrap().to_hoa(None, None).unwrap();
        let cases: Vec<(String, usize, &str)> = vec![
            (ok.replacen("HOA: v1", "HOA: v2", 1), 1, "HOA: v1"),
            (ok.replacen("Start: 0", "Start: 7", 1), 3, "out of range"),
            (ok.replacen("Inf(0)", "Fin(0)", 1), 6, "not supported"),
            (ok.replacen("[1] 2", "[1] 9", 1), 13, "target state 9"),
            (ok.replacen("[0&!1] 0", "[0] 0", 1), 13, "line 12"),
            (ok.replacen("[1] 2", "[5] 2", 1), 13, "index 5"),
            (ok.replacen("[1] 2", "[1 2", 1), 13, "expected `]`"),
            (ok.replacen("[1] 2", "1 2", 1), 13, "implicit"),
            (ok.replacen("--END--\n", "", 1), 17, "--END--"),
            (ok.replacen("[1] 2", "[1] 2 {0}", 1), 13, "transition-based"),
        ];
        for (text, line, msg) in cases {
            let (l, m) = line_of(Dfa::from_hoa(&text, None).unwrap_err());
            assert!(m.contains(msg), "{m}\n{text}");
            assert_eq!(l, line, "{m}\n{text}");
        }
        let known = vec!["a".to_string()];
        let (l, m) = line_of(Dfa::from_hoa(&ok, Some(&known)).unwrap_err());
        assert!(m.contains("\"b\" is not a region") && l == 4, "{l} {m}");
        // G F a has no good prefix: nothing to reach.
        let t = "HOA: v1\nStates: 2\nStart: 0\nAP: 1 \"a\"\nAcceptance: 1 Inf(0)\n--BODY--\n\
                 State: 0\n[0] 1\n[!0] 0\nState: 1 {0}\n[0] 1\n[!0] 0\n--END--\n";
        let (l, m) = line_of(Dfa::from_hoa(t, None).unwrap_err());
        assert!(m.contains("not co-safe") && l == 10, "{l} {m}");
    }

    #[test]
    fn non_terminal_buchi_acceptance_reads_as_good_prefixes() {
        // F a as a Büchi automaton whose accepting state is left again: state 1 {0} on `a`,
        // back to 2 (non-accepting, but every run from 2 revisits 1 or 3). Still F a.
        let t = "HOA: v1\nStates: 4\nStart: 0\nAP: 1 \"a\"\nAcceptance: 1 Inf(0)\n--BODY--\n\
                 State: 0\n[0] 1\n[!0] 0\nState: 1 {0}\n[t] 2\nState: 2\n[t] 3\n\
                 State: 3 {0}\n[t] 1\n--END--\n";
        let d = Dfa::from_hoa(t, None).unwrap();
        assert_eq!(d.to_dot(), Dfa::parse("F a").unwrap().to_dot());
    }

    #[test]
    fn task_text_dispatch() {
        let d = Dfa::parse("F a").unwrap();
        let hoa = d.to_hoa(None, None).unwrap();
        let from_hoa = Dfa::from_task_text(&hoa, None).unwrap();
        let from_formula = Dfa::from_task_text("F a", None).unwrap();
        assert_eq!(from_hoa.to_dot(), from_formula.to_dot());
    }
}
