//! Bond graph drawings in the paper's notation: element labels (`I:M1`,
//! `TF:r_w`, `0`, `1`), power bonds with a half-arrow at the head, the
//! causal stroke at the end that receives the effort, signal bonds as full
//! arrows into the elements they modulate, and the problems causality
//! analysis found (derivative causality, algebraic loops, conflicts) in
//! colour, with a legend line each. Where two bonds leave an element close
//! together their ends move back along their lines until their strokes and
//! half-arrows are apart; a PNG is laid out again for its canvas's shape.

use std::path::Path;

use bondcell_causality::Causality;
use bondcell_graph::{BondGraph, BondId, ElementId, ElementKind, End, SignalId, SignalSource};

use crate::error::PlotError;
use crate::font::Font;
use crate::layout::{layout, BoxRect, Geometry, ELEMENT_SIZE, SIGNAL_SIZE};
use crate::scene::{Anchor, Item, Pt, Scene, Seg, Stroke};
use crate::style::{Color, Dash};
use crate::write::write_atomic;

const INK: Color = Color::rgb(0x10, 0x10, 0x10);
const DERIVATIVE: Color = Color::rgb(0xc6, 0x28, 0x28);
const LOOP: Color = Color::rgb(0x6a, 0x1b, 0x9a);
const CONFLICT: Color = Color::rgb(0xe6, 0x5c, 0x00);
const SIGNAL: Color = Color::rgb(0x1f, 0x5f, 0x8b);

const BOND_WIDTH: f32 = 1.5;
const HIGHLIGHT_WIDTH: f32 = 2.4;
const STROKE_HALF: f32 = 7.0;
const BARB_LEN: f32 = 11.0;
const BARB_SIDE: f32 = 6.5;
const ARROW_LEN: f32 = 9.0;
const ARROW_HALF: f32 = 3.8;
const TITLE_SIZE: f32 = 16.0;
const NOTE_SIZE: f32 = 12.5;
const CAPTION_SIZE: f32 = 12.0;
const MARGIN: f32 = 18.0;
/// Most px that [`Drawing::fit`] adds to a gap between rows (the usual gap
/// is 50 px) and between columns (66 px).
const MAX_EXTRA_ROW_GAP: f32 = 110.0;
const MAX_EXTRA_COL_GAP: f32 = 120.0;

/// What an element or bond is highlighted for.
#[derive(Clone, Copy, PartialEq, Eq, Debug, PartialOrd, Ord)]
enum Mark {
    Loop,
    Derivative,
    Conflict,
}

impl Mark {
    fn color(self) -> Color {
        match self {
            Mark::Derivative => DERIVATIVE,
            Mark::Loop => LOOP,
            Mark::Conflict => CONFLICT,
        }
    }
    fn dash(self) -> Dash {
        match self {
            Mark::Derivative => Dash::Solid,
            Mark::Loop => Dash::Dashed,
            Mark::Conflict => Dash::Dotted,
        }
    }
    fn words(self) -> &'static str {
        match self {
            Mark::Derivative => "red, solid box",
            Mark::Loop => "purple, dashed box",
            Mark::Conflict => "orange, dotted box",
        }
    }
}

/// A legend line under the drawing.
#[derive(Clone, Debug, PartialEq)]
struct Note {
    mark: Mark,
    text: String,
}

/// A drawn bond graph. Build one with [`draw`]; write it with
/// [`Drawing::write_svg`] or [`Drawing::write_png`].
#[derive(Clone, Debug)]
pub struct Drawing {
    body: Vec<Item>,
    body_w: f32,
    body_h: f32,
    boxes: Vec<BoxRect>,
    signal_boxes: Vec<Option<BoxRect>>,
    bond_ends: Vec<(Pt, Pt)>,
    /// By bond: the segments drawn for it (line, half-arrow barb, causal
    /// stroke), in body px.
    marks: Vec<Vec<(Pt, Pt)>>,
    notes: Vec<Note>,
    title: Option<String>,
    caption: Option<String>,
    /// What the drawing was made from, to lay it out again for a canvas.
    graph: BondGraph,
    causality: Causality,
    col_gaps: usize,
    row_gaps: usize,
}

/// Draw `graph` with the strokes of `causality`, which must come from
/// [`bondcell_causality::assign`] on the same graph.
///
/// ```
/// let g = bondcell_models::fig1();
/// let c = bondcell_causality::assign(&g);
/// let svg = bondcell_plot::draw(&g, &c).title("Fig. 1(b)").to_svg_string();
/// assert!(svg.contains("I:M1") && svg.contains("R:D1"));
/// ```
pub fn draw(graph: &BondGraph, causality: &Causality) -> Drawing {
    // A causality assigned to another graph cannot index this one: draw
    // with this graph's own instead of failing.
    let own;
    let causality = if causality.bond_count() == graph.bond_count() {
        causality
    } else {
        own = bondcell_causality::assign(graph);
        &own
    };
    build(graph, causality, (0.0, 0.0))
}

/// The drawing with `extra` px added to the gaps between columns and rows.
fn build(graph: &BondGraph, causality: &Causality, extra: (f32, f32)) -> Drawing {
    let font = Font::embedded();
    let geo = layout(graph, &font, extra);
    let highlights = Highlights::of(graph, causality);
    let mut sc = Scene::new(geo.width, geo.height);
    let boxes = geo.elements.clone();
    let strokes: Vec<Option<End>> = graph.bonds().map(|(b, _)| causality.stroke(b)).collect();
    let bond_ends = bond_ends(graph, &boxes, &strokes);
    let bond_segments = draw_bonds(&mut sc, graph, causality, &bond_ends, &strokes, &highlights);
    draw_signals(&mut sc, &font, graph, &geo, &bond_ends);
    draw_element_labels(&mut sc, &font, graph, causality, &boxes, &highlights);
    Drawing {
        body: sc.items,
        body_w: geo.width,
        body_h: geo.height,
        boxes,
        signal_boxes: geo.signals,
        bond_ends,
        marks: bond_segments,
        notes: highlights.notes,
        title: None,
        caption: None,
        graph: graph.clone(),
        causality: causality.clone(),
        col_gaps: geo.col_gaps,
        row_gaps: geo.row_gaps,
    }
}

/// An element's name in notes and groups: a junction by its symbol and
/// name, another element by its label; an index not in the graph as
/// `#i` (a causality of another graph must not panic).
fn element_label(graph: &BondGraph, x: ElementId) -> String {
    if x.index() >= graph.element_count() {
        return format!("#{}", x.index());
    }
    let el = graph.element(x);
    if el.kind.is_junction() {
        format!("{} ({})", el.kind.symbol(), el.name)
    } else {
        el.label()
    }
}

fn centre(b: &BoxRect) -> Pt {
    let (x, y) = b.center();
    Pt::new(x, y)
}

/// What causality analysis found, by element and by bond, and the legend
/// lines that explain it.
struct Highlights {
    elements: Vec<Option<Mark>>,
    bonds: Vec<Option<Mark>>,
    notes: Vec<Note>,
}

impl Highlights {
    /// Loops, then derivative causality, then conflicts: the most serious
    /// last, so that it wins where they meet.
    fn of(graph: &BondGraph, causality: &Causality) -> Highlights {
        let mut h = Highlights {
            elements: vec![None; graph.element_count()],
            bonds: vec![None; graph.bond_count()],
            notes: Vec::new(),
        };
        if !causality.algebraic_loops.is_empty() {
            h.mark_loops(graph, causality);
        }
        if !causality.derivative.is_empty() {
            h.mark_derivative(graph, causality);
        }
        if !causality.conflicts.is_empty() {
            h.mark_conflicts(graph, causality);
        }
        h
    }

    fn element(&mut self, x: ElementId, m: Mark) {
        if let Some(slot) = self.elements.get_mut(x.index()) {
            *slot = Some(slot.map_or(m, |old| old.max(m)));
        }
    }

    fn bond(&mut self, b: BondId, m: Mark) {
        if let Some(slot) = self.bonds.get_mut(b.index()) {
            *slot = Some(slot.map_or(m, |old| old.max(m)));
        }
    }

    fn mark_loops(&mut self, graph: &BondGraph, causality: &Causality) {
        let mut names = Vec::new();
        for l in &causality.algebraic_loops {
            for &x in l.resistors.iter().chain(&l.elements) {
                self.element(x, Mark::Loop);
                let name = element_label(graph, x);
                if !names.contains(&name) {
                    names.push(name);
                }
            }
            for &b in &l.bonds {
                self.bond(b, Mark::Loop);
            }
        }
        self.notes.push(Note {
            mark: Mark::Loop,
            text: format!(
                "algebraic loop{} (solved simultaneously): {}",
                if causality.algebraic_loops.len() > 1 {
                    "s"
                } else {
                    ""
                },
                names.join(", ")
            ),
        });
    }

    /// An element in derivative causality, and every bond at it.
    fn mark_derivative(&mut self, graph: &BondGraph, causality: &Causality) {
        let mut names = Vec::new();
        for d in &causality.derivative {
            self.element(d.element, Mark::Derivative);
            if d.element.index() < graph.element_count() {
                for &b in &graph.element(d.element).bonds {
                    self.bond(b, Mark::Derivative);
                }
            }
            names.push(element_label(graph, d.element));
        }
        self.notes.push(Note {
            mark: Mark::Derivative,
            text: format!(
                "derivative causality (no state of its own): {}",
                names.join(", ")
            ),
        });
    }

    fn mark_conflicts(&mut self, graph: &BondGraph, causality: &Causality) {
        let mut parts = Vec::new();
        for c in &causality.conflicts {
            self.element(c.at, Mark::Conflict);
            for &b in &c.bonds {
                self.bond(b, Mark::Conflict);
            }
            parts.push(format!("{} ({})", element_label(graph, c.at), c.rule.id()));
        }
        self.notes.push(Note {
            mark: Mark::Conflict,
            text: format!("causality conflict at {}", parts.join(", ")),
        });
    }
}

/// Where each power bond's line starts and ends: on the label boxes,
/// then moved back from the elements where the marks of two bonds at one
/// element would come too close.
fn bond_ends(graph: &BondGraph, boxes: &[BoxRect], strokes: &[Option<End>]) -> Vec<(Pt, Pt)> {
    let mut ends: Vec<(Pt, Pt)> = graph
        .bonds()
        .map(
            |(_, bond)| match (boxes.get(bond.tail.index()), boxes.get(bond.head.index())) {
                (Some(tb), Some(hb)) => {
                    let (ct, ch) = (centre(tb), centre(hb));
                    (exit_point(tb, ct, ch), exit_point(hb, ch, ct))
                }
                _ => (Pt::default(), Pt::default()),
            },
        )
        .collect();
    let attached: Vec<(usize, usize)> = graph
        .bonds()
        .map(|(_, b)| (b.tail.index(), b.head.index()))
        .collect();
    clear_ends(&mut ends, strokes, &attached, graph.element_count());
    ends
}

/// The power bonds, each in a group that says what it connects and
/// where its effort goes; the segments drawn for each.
fn draw_bonds(
    sc: &mut Scene,
    graph: &BondGraph,
    causality: &Causality,
    bond_ends: &[(Pt, Pt)],
    strokes: &[Option<End>],
    highlights: &Highlights,
) -> Vec<Vec<(Pt, Pt)>> {
    let label_of = |x: ElementId| element_label(graph, x);
    let mut marks = Vec::with_capacity(graph.bond_count());
    for (bid, bond) in graph.bonds() {
        let (a, b) = bond_ends[bid.index()];
        let segs = bond_marks(a, b, strokes[bid.index()]);
        let mark = highlights.bonds.get(bid.index()).copied().flatten();
        let color = mark.map_or(INK, Mark::color);
        let width = if mark.is_some() {
            HIGHLIGHT_WIDTH
        } else {
            BOND_WIDTH
        };
        let st = Stroke {
            color,
            width,
            dash: Dash::Solid,
            round: true,
        };
        sc.group(&format!(
            "bond {}: {} ⇀ {}{}",
            bond.name,
            label_of(bond.tail),
            label_of(bond.head),
            match causality.stroke(bid) {
                Some(End::Head) => format!(", effort into {}", label_of(bond.head)),
                Some(End::Tail) => format!(", effort into {}", label_of(bond.tail)),
                None => ", no causality".to_string(),
            }
        ));
        for (k, &(p, q)) in segs.iter().enumerate() {
            // The third segment is the causal stroke: a little heavier,
            // square ends.
            let st = if k == 2 {
                Stroke {
                    width: width + 0.6,
                    round: false,
                    ..st
                }
            } else {
                st
            };
            sc.line(p, q, st);
        }
        marks.push(segs);
        sc.end_group();
    }
    marks
}

/// Signal bonds: full arrows into the modulated elements, around the
/// other labels.
fn draw_signals(
    sc: &mut Scene,
    font: &Font,
    graph: &BondGraph,
    geo: &Geometry,
    bond_ends: &[(Pt, Pt)],
) {
    let boxes = &geo.elements;
    let obstacles: Vec<BoxRect> = boxes
        .iter()
        .copied()
        .chain(geo.signals.iter().flatten().copied())
        .collect();
    for (sid, s) in graph.signals() {
        let Some((start, start_box)) = signal_start(sid, &s.source, geo, bond_ends) else {
            continue;
        };
        if !s.targets.iter().any(|t| t.index() < boxes.len()) {
            continue;
        }
        let what = signal_words(graph, &s.source);
        sc.group(&format!("signal {} ({what})", s.name));
        if let (Some(b), true) = (start_box, crate::layout::has_label(&s.source)) {
            let cap = font.cap_height(SIGNAL_SIZE);
            let (cx, cy) = b.center();
            sc.text(
                Pt::new(cx, cy + cap / 2.0),
                &s.name,
                SIGNAL_SIZE,
                Anchor::Middle,
                SIGNAL,
            );
        }
        if start_box.is_none() {
            sc.dot(start, 2.2, SIGNAL);
        }
        for t in &s.targets {
            let Some(tb) = boxes.get(t.index()) else {
                continue;
            };
            let skip: Vec<BoxRect> = [Some(*tb), start_box].into_iter().flatten().collect();
            let others: Vec<BoxRect> = obstacles
                .iter()
                .copied()
                .filter(|o| !skip.contains(o))
                .collect();
            signal_arrow(sc, start, start_box, tb, &others);
        }
        sc.end_group();
    }
}

/// Where a signal's arrows start, and the box they leave if any: its own
/// label, the middle of the bond it reads, or the element whose state it
/// reads.
fn signal_start(
    sid: SignalId,
    source: &SignalSource,
    geo: &Geometry,
    bond_ends: &[(Pt, Pt)],
) -> Option<(Pt, Option<BoxRect>)> {
    match *source {
        SignalSource::Input
        | SignalSource::Expr(_)
        | SignalSource::Integral { .. }
        | SignalSource::Sampled { .. } => geo
            .signals
            .get(sid.index())
            .copied()
            .flatten()
            .map(|b| (centre(&b), Some(b))),
        SignalSource::Effort(b) | SignalSource::Flow(b) => bond_ends
            .get(b.index())
            .map(|&(p, q)| (Pt::new((p.x + q.x) / 2.0, (p.y + q.y) / 2.0), None)),
        SignalSource::State(x) => geo.elements.get(x.index()).map(|b| (centre(b), Some(*b))),
    }
}

/// What a signal reads, in words, for its group's title.
fn signal_words(graph: &BondGraph, source: &SignalSource) -> String {
    match *source {
        SignalSource::Effort(b) if b.index() < graph.bond_count() => {
            format!("effort of bond {}", graph.bond(b).name)
        }
        SignalSource::Flow(b) if b.index() < graph.bond_count() => {
            format!("flow of bond {}", graph.bond(b).name)
        }
        SignalSource::State(x) if x.index() < graph.element_count() => {
            format!("state of {}", graph.element(x).name)
        }
        SignalSource::Input => "input".to_string(),
        SignalSource::Integral { .. } => "integral".to_string(),
        SignalSource::Sampled { .. } => "sampled".to_string(),
        _ => "expression".to_string(),
    }
}

/// The element labels, each in a group that names its kind and storage
/// causality, highlighted ones in their colour with a frame.
fn draw_element_labels(
    sc: &mut Scene,
    font: &Font,
    graph: &BondGraph,
    causality: &Causality,
    boxes: &[BoxRect],
    highlights: &Highlights,
) {
    let cap = font.cap_height(ELEMENT_SIZE);
    for (x, el) in graph.elements() {
        let Some(b) = boxes.get(x.index()) else {
            continue;
        };
        let mark = highlights.elements.get(x.index()).copied().flatten();
        let kind = kind_words(el.kind);
        let storage = match causality.storage_causality(x) {
            Some(bondcell_causality::StorageCausality::Integral) => ", integral causality",
            Some(bondcell_causality::StorageCausality::Derivative) => ", derivative causality",
            None => "",
        };
        sc.group(&format!("{} — {kind} `{}`{storage}", el.label(), el.name));
        if let Some(m) = mark {
            // Inside the box, so that strokes on its outline stay visible.
            let inset = if el.kind.is_junction() { 5.0 } else { 1.5 };
            sc.rect(
                (
                    b.x + inset,
                    b.y + inset,
                    b.w - 2.0 * inset,
                    b.h - 2.0 * inset,
                ),
                None,
                Some(Stroke {
                    color: m.color(),
                    width: 1.4,
                    dash: m.dash(),
                    round: false,
                }),
                1.0,
            );
        }
        let (cx, cy) = b.center();
        sc.text(
            Pt::new(cx, cy + cap / 2.0),
            &el.label(),
            ELEMENT_SIZE,
            Anchor::Middle,
            mark.map_or(INK, Mark::color),
        );
        sc.end_group();
    }
}

/// Closest the centre lines of two bonds' marks (line, half-arrow, causal
/// stroke) may come near an element they share, in px: with strokes 2.1 px
/// wide this leaves a gap of about 4 px.
const CLEARANCE: f32 = 6.0;
/// How far a bond's end may move back from its element's label box.
const MAX_RETREAT: f32 = 22.0;
/// Shortest a bond may become by moving back.
const MIN_BOND: f32 = 34.0;
/// Bonds on either side, in the order of directions around an element,
/// whose marks are kept apart from a bond's.
const NEIGHBOURS: usize = 3;
/// The part of a bond's line, from an end, that counts as near its element.
const NEAR: f32 = 30.0;

/// The segments of a bond from `a` (tail) to `b` (head): the line, the
/// half-arrow's barb at the head (on the left of the direction of power:
/// up for a bond pointing right) and the causal stroke, if any, across
/// the end that receives the effort.
fn bond_marks(a: Pt, b: Pt, stroke: Option<End>) -> Vec<(Pt, Pt)> {
    let (dx, dy) = (b.x - a.x, b.y - a.y);
    let len = dx.hypot(dy);
    if len <= 1e-3 {
        return Vec::new();
    }
    let u = Pt::new(dx / len, dy / len);
    let nl = Pt::new(u.y, -u.x);
    let barb = BARB_LEN.min(len * 0.45);
    let mut v = vec![
        (a, b),
        (
            b,
            Pt::new(
                b.x - barb * u.x + BARB_SIDE * nl.x,
                b.y - barb * u.y + BARB_SIDE * nl.y,
            ),
        ),
    ];
    if let Some(end) = stroke {
        let e = if end == End::Head { b } else { a };
        v.push((
            Pt::new(e.x + STROKE_HALF * nl.x, e.y + STROKE_HALF * nl.y),
            Pt::new(e.x - STROKE_HALF * nl.x, e.y - STROKE_HALF * nl.y),
        ));
    }
    v
}

/// The marks of a bond near one of its ends (`head` or tail): the stroke
/// and barb there, and the first [`NEAR`] px of the line.
fn marks_near(a: Pt, b: Pt, stroke: Option<End>, head: bool) -> Vec<(Pt, Pt)> {
    let all = bond_marks(a, b, stroke);
    let Some(&(p, q)) = all.first() else {
        return all;
    };
    let len = (q.x - p.x).hypot(q.y - p.y);
    let t = (NEAR / len).min(1.0);
    let mut near = Vec::with_capacity(3);
    if head {
        near.push((Pt::new(q.x + t * (p.x - q.x), q.y + t * (p.y - q.y)), q));
        near.push(all[1]);
    } else {
        near.push((p, Pt::new(p.x + t * (q.x - p.x), p.y + t * (q.y - p.y))));
    }
    if let Some(&s) = all.get(2) {
        if (stroke == Some(End::Head)) == head {
            near.push(s);
        }
    }
    near
}

/// Distance between the segments `p1`-`p2` and `q1`-`q2`.
pub(crate) fn segment_distance(p1: Pt, p2: Pt, q1: Pt, q2: Pt) -> f32 {
    let cross = |o: Pt, a: Pt, b: Pt| (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x);
    let (d1, d2) = (cross(q1, q2, p1), cross(q1, q2, p2));
    let (d3, d4) = (cross(p1, p2, q1), cross(p1, p2, q2));
    if d1 * d2 < 0.0 && d3 * d4 < 0.0 {
        return 0.0;
    }
    let ps = |p: Pt, a: Pt, b: Pt| {
        let (dx, dy) = (b.x - a.x, b.y - a.y);
        let l2 = dx * dx + dy * dy;
        let t = if l2 == 0.0 {
            0.0
        } else {
            (((p.x - a.x) * dx + (p.y - a.y) * dy) / l2).clamp(0.0, 1.0)
        };
        (p.x - a.x - t * dx).hypot(p.y - a.y - t * dy)
    };
    ps(p1, q1, q2)
        .min(ps(p2, q1, q2))
        .min(ps(q1, p1, p2))
        .min(ps(q2, p1, p2))
}

fn min_distance(a: &[(Pt, Pt)], b: &[(Pt, Pt)]) -> f32 {
    let mut m = f32::INFINITY;
    for &(p, q) in a {
        for &(r, s) in b {
            m = m.min(segment_distance(p, q, r, s));
        }
    }
    m
}

/// Move the ends of bonds back along their lines, away from the element
/// they share, until the marks of any two bonds at one element are
/// [`CLEARANCE`] apart: bonds leave a junction in different directions, so
/// moving back spreads them. Each end moves at most [`MAX_RETREAT`] px
/// and no bond gets shorter than [`MIN_BOND`] (bonds drawn on top of each
/// other cannot be separated this way and stay as they are).
fn clear_ends(
    ends: &mut [(Pt, Pt)],
    strokes: &[Option<End>],
    attached: &[(usize, usize)],
    n: usize,
) {
    const STEP: f32 = 1.0;
    let mut at: Vec<Vec<(usize, bool)>> = vec![Vec::new(); n];
    for (k, &(t, h)) in attached.iter().enumerate() {
        if t < n && h < n && t != h {
            at[t].push((k, false));
            at[h].push((k, true));
        }
    }
    let mut moved = vec![(0.0f32, 0.0f32); ends.len()];
    for bonds in at.iter_mut().filter(|b| b.len() > 1) {
        // Around the element in the order of their directions: marks can
        // only meet those of the next few bonds in this order, which keeps
        // the work linear in the number of bonds.
        let dir = |&(k, head): &(usize, bool)| {
            let (a, b) = ends[k];
            let (p, q) = if head { (b, a) } else { (a, b) };
            (q.y - p.y).atan2(q.x - p.x)
        };
        bonds.sort_by(|x, y| dir(x).total_cmp(&dir(y)));
        let m = bonds.len();
        let reach = NEIGHBOURS.min(m - 1);
        for _ in 0..(MAX_RETREAT / STEP) as usize {
            let near: Vec<Vec<(Pt, Pt)>> = bonds
                .iter()
                .map(|&(k, head)| {
                    let (a, b) = ends[k];
                    marks_near(a, b, strokes[k], head)
                })
                .collect();
            let mut push = vec![false; m];
            for i in 0..m {
                for step in 1..=reach {
                    let j = (i + step) % m;
                    // With few bonds, the circular order meets a pair twice.
                    if m <= 2 * reach && j < i {
                        continue;
                    }
                    if bonds[i].0 == bonds[j].0 {
                        continue;
                    }
                    if min_distance(&near[i], &near[j]) < CLEARANCE {
                        push[i] = true;
                        push[j] = true;
                    }
                }
            }
            let mut any = false;
            for (&(k, head), _) in bonds.iter().zip(&push).filter(|(_, &p)| p) {
                let (a, b) = ends[k];
                let len = (b.x - a.x).hypot(b.y - a.y);
                let done = if head { moved[k].1 } else { moved[k].0 };
                if len - STEP < MIN_BOND || done + STEP > MAX_RETREAT {
                    continue;
                }
                let u = Pt::new((b.x - a.x) / len, (b.y - a.y) / len);
                if head {
                    ends[k].1 = Pt::new(b.x - STEP * u.x, b.y - STEP * u.y);
                    moved[k].1 += STEP;
                } else {
                    ends[k].0 = Pt::new(a.x + STEP * u.x, a.y + STEP * u.y);
                    moved[k].0 += STEP;
                }
                any = true;
            }
            if !any {
                break;
            }
        }
    }
}

fn kind_words(k: ElementKind) -> &'static str {
    match k {
        ElementKind::Se => "effort source",
        ElementKind::Sf => "flow source",
        ElementKind::MSe => "modulated effort source",
        ElementKind::MSf => "modulated flow source",
        ElementKind::R => "resistance",
        ElementKind::C => "capacitance",
        ElementKind::I => "inertance",
        ElementKind::TF => "transformer",
        ElementKind::MTF => "modulated transformer",
        ElementKind::GY => "gyrator",
        ElementKind::MGY => "modulated gyrator",
        ElementKind::Zero => "0-junction",
        ElementKind::One => "1-junction",
    }
}

/// Where the ray from `from` (inside `b`) towards `to` leaves `b`.
fn exit_point(b: &BoxRect, from: Pt, to: Pt) -> Pt {
    let (dx, dy) = (to.x - from.x, to.y - from.y);
    let mut t = f32::INFINITY;
    for (p, q) in [
        (dx, b.x + b.w - from.x),
        (-dx, from.x - b.x),
        (dy, b.y + b.h - from.y),
        (-dy, from.y - b.y),
    ] {
        if p > 1e-9 {
            t = t.min(q / p);
        }
    }
    if t.is_finite() {
        Pt::new(from.x + t * dx, from.y + t * dy)
    } else {
        from
    }
}

fn quad_at(a: Pt, c: Pt, b: Pt, t: f32) -> Pt {
    let u = 1.0 - t;
    Pt::new(
        u * u * a.x + 2.0 * u * t * c.x + t * t * b.x,
        u * u * a.y + 2.0 * u * t * c.y + t * t * b.y,
    )
}

fn hits(boxes: &[BoxRect], p: Pt) -> bool {
    boxes.iter().any(|b| {
        p.x > b.x - 2.0 && p.x < b.x + b.w + 2.0 && p.y > b.y - 2.0 && p.y < b.y + b.h + 2.0
    })
}

/// A signal arrow from `start` to the box `target`, straight when that
/// misses the other labels, else bent.
fn signal_arrow(
    sc: &mut Scene,
    start: Pt,
    start_box: Option<BoxRect>,
    target: &BoxRect,
    others: &[BoxRect],
) {
    let (tx, ty) = target.center();
    let tc = Pt::new(tx, ty);
    let (dx, dy) = (tc.x - start.x, tc.y - start.y);
    let len = dx.hypot(dy);
    if len < 1e-3 {
        return;
    }
    let mid = Pt::new((start.x + tc.x) / 2.0, (start.y + tc.y) / 2.0);
    let normal = Pt::new(-dy / len, dx / len);
    let mut control = mid;
    for k in [0.0f32, 0.25, -0.25, 0.45, -0.45, 0.7, -0.7] {
        let c = Pt::new(mid.x + k * len * normal.x, mid.y + k * len * normal.y);
        let clear = (1..20).all(|i| !hits(others, quad_at(start, c, tc, i as f32 / 20.0)));
        if clear {
            control = c;
            break;
        }
    }
    // The ends leave the boxes towards the control point (on the straight
    // line when there is no bend).
    let a = match start_box {
        Some(b) => exit_point(&b, start, control),
        None => start,
    };
    let b = exit_point(target, tc, control);
    let st = Stroke {
        color: SIGNAL,
        width: 1.1,
        dash: Dash::Solid,
        round: true,
    };
    // Direction of arrival at the tip.
    let (ux, uy) = (b.x - control.x, b.y - control.y);
    let ul = ux.hypot(uy).max(1e-6);
    let u = Pt::new(ux / ul, uy / ul);
    let base = Pt::new(b.x - ARROW_LEN * u.x, b.y - ARROW_LEN * u.y);
    if control == mid {
        sc.line(a, base, st);
    } else {
        sc.items.push(Item::Path {
            segs: vec![Seg::Move(a), Seg::Quad(control, base)],
            fill: None,
            stroke: Some(st),
            opacity: 1.0,
        });
    }
    sc.polygon(
        &[
            b,
            Pt::new(base.x + ARROW_HALF * u.y, base.y - ARROW_HALF * u.x),
            Pt::new(base.x - ARROW_HALF * u.y, base.y + ARROW_HALF * u.x),
        ],
        SIGNAL,
        None,
    );
}

impl Drawing {
    /// A title above the drawing.
    pub fn title(mut self, title: impl Into<String>) -> Drawing {
        self.title = Some(title.into());
        self
    }

    /// A caption under the drawing (wrapped; `\n` starts a paragraph).
    pub fn caption(mut self, caption: impl Into<String>) -> Drawing {
        self.caption = Some(caption.into());
        self
    }

    /// The legend lines that explain the colours (empty when nothing is
    /// highlighted).
    pub fn notes(&self) -> Vec<String> {
        self.notes
            .iter()
            .map(|n| format!("{}: {}", n.mark.words(), n.text))
            .collect()
    }

    /// Natural size in px (the size of the SVG).
    pub fn size(&self) -> (u32, u32) {
        let (_, w, h) = self.frame(&Font::embedded());
        (w.ceil() as u32, h.ceil() as u32)
    }

    /// The label box of an element, in the drawing's px.
    pub fn element_box(&self, element: ElementId) -> Option<BoxRect> {
        let (o, _, _) = self.frame(&Font::embedded());
        self.boxes
            .get(element.index())
            .map(|b| b.translate(o.x, o.y))
    }

    /// The label box of an input or expression signal, if it has one.
    pub fn signal_box(&self, signal: SignalId) -> Option<BoxRect> {
        let (o, _, _) = self.frame(&Font::embedded());
        self.signal_boxes
            .get(signal.index())
            .copied()
            .flatten()
            .map(|b| b.translate(o.x, o.y))
    }

    /// Where a power bond's line starts (tail) and ends (head), in px.
    pub fn bond_ends(&self, bond: BondId) -> Option<((f32, f32), (f32, f32))> {
        let (o, _, _) = self.frame(&Font::embedded());
        self.bond_ends
            .get(bond.index())
            .map(|(a, b)| ((a.x + o.x, a.y + o.y), (b.x + o.x, b.y + o.y)))
    }

    /// The segments drawn for a power bond, in px: its line, the barb of
    /// its half-arrow and, when causality gave it one, its causal stroke.
    pub fn bond_marks(&self, bond: BondId) -> Vec<((f32, f32), (f32, f32))> {
        let (o, _, _) = self.frame(&Font::embedded());
        self.marks.get(bond.index()).map_or_else(Vec::new, |m| {
            m.iter()
                .map(|(a, b)| ((a.x + o.x, a.y + o.y), (b.x + o.x, b.y + o.y)))
                .collect()
        })
    }

    /// The same drawing laid out again for a canvas of `width`×`height`
    /// px: the gaps between rows (for a canvas taller than the drawing) or
    /// between columns (for a wider one) grow, up to a limit, so that the
    /// drawing scaled to fit fills the canvas; labels keep their size
    /// relative to each other. [`Drawing::to_png`] draws this.
    pub fn fit(&self, width: u32, height: u32) -> Drawing {
        let font = Font::embedded();
        let relaid = |extra: (f32, f32)| Drawing {
            title: self.title.clone(),
            caption: self.caption.clone(),
            ..build(&self.graph, &self.causality, extra)
        };
        let base = relaid((0.0, 0.0));
        if width == 0 || height == 0 {
            return base;
        }
        let want = width as f32 / height as f32;
        let (_, w0, h0) = base.frame(&font);
        let extra = if w0 / h0 > want {
            if base.row_gaps == 0 {
                return base;
            }
            let dh = w0 / want - h0;
            (0.0, (dh / base.row_gaps as f32).min(MAX_EXTRA_ROW_GAP))
        } else {
            if base.col_gaps == 0 {
                return base;
            }
            // The body may be narrower than the title: widen what shows.
            let dw = want * h0 - w0.max(base.body_w);
            (
                (dw / base.col_gaps as f32).clamp(0.0, MAX_EXTRA_COL_GAP),
                0.0,
            )
        };
        relaid(extra)
    }

    /// Offset of the body and the full size, given title, notes and caption.
    fn frame(&self, font: &Font) -> (Pt, f32, f32) {
        let (lines, w, _) = self.text_blocks(font);
        let top = match &self.title {
            Some(t) if !t.is_empty() => MARGIN + font.ascent(TITLE_SIZE) + font.descent(TITLE_SIZE),
            _ => 0.0,
        };
        let line_h = |s: f32| font.ascent(s) + font.descent(s);
        let notes_h = if self.notes.is_empty() {
            0.0
        } else {
            self.notes.len() as f32 * line_h(NOTE_SIZE) * 1.25 + 4.0
        };
        let caption_h = if lines.is_empty() {
            0.0
        } else {
            lines.len() as f32 * line_h(CAPTION_SIZE) * 1.1 + 8.0
        };
        let extra = if notes_h + caption_h > 0.0 {
            MARGIN
        } else {
            0.0
        };
        let h = top + self.body_h + notes_h + caption_h + extra;
        (Pt::new((w - self.body_w) / 2.0, top), w, h)
    }

    /// Caption lines, full width, and width of the widest note.
    fn text_blocks(&self, font: &Font) -> (Vec<String>, f32, f32) {
        let note_w = self
            .notes()
            .iter()
            .map(|n| 30.0 + font.width(n, NOTE_SIZE))
            .fold(0.0f32, f32::max);
        let title_w = self
            .title
            .as_deref()
            .map_or(0.0, |t| font.width(t, TITLE_SIZE));
        let mut w = self
            .body_w
            .max(note_w + 2.0 * MARGIN)
            .max(title_w + 2.0 * MARGIN);
        let lines = match &self.caption {
            Some(c) if !c.trim().is_empty() => {
                w = w.max(480.0);
                font.wrap(c, CAPTION_SIZE, w - 2.0 * MARGIN)
            }
            _ => Vec::new(),
        };
        (lines, w, note_w)
    }

    fn scene(&self, font: &Font) -> Scene {
        let (o, w, h) = self.frame(font);
        let (lines, _, _) = self.text_blocks(font);
        let mut sc = Scene::new(w, h);
        if let Some(t) = self.title.as_deref().filter(|t| !t.is_empty()) {
            sc.text(
                Pt::new(w / 2.0, MARGIN + font.ascent(TITLE_SIZE)),
                t,
                TITLE_SIZE,
                Anchor::Middle,
                INK,
            );
        }
        sc.items
            .extend(self.body.iter().map(|it| translate(it, o.x, o.y)));
        let mut y = o.y + self.body_h;
        for (note, text) in self.notes.iter().zip(self.notes()) {
            y += font.ascent(NOTE_SIZE);
            let cap = font.cap_height(NOTE_SIZE);
            let m = note.mark;
            sc.rect(
                (MARGIN, y - cap - 1.5, 22.0, cap + 3.0),
                None,
                Some(Stroke {
                    color: m.color(),
                    width: 1.4,
                    dash: m.dash(),
                    round: false,
                }),
                1.0,
            );
            sc.text(
                Pt::new(MARGIN + 30.0, y),
                &text,
                NOTE_SIZE,
                Anchor::Start,
                INK,
            );
            y +=
                font.descent(NOTE_SIZE) + 0.25 * (font.ascent(NOTE_SIZE) + font.descent(NOTE_SIZE));
        }
        if !lines.is_empty() {
            y += 8.0;
            for l in &lines {
                y += font.ascent(CAPTION_SIZE);
                sc.text(Pt::new(MARGIN, y), l, CAPTION_SIZE, Anchor::Start, INK);
                y += font.descent(CAPTION_SIZE)
                    + 0.1 * (font.ascent(CAPTION_SIZE) + font.descent(CAPTION_SIZE));
            }
        }
        sc
    }

    /// The drawing as an SVG document at its natural size.
    pub fn to_svg_string(&self) -> String {
        let font = Font::embedded();
        let sc = self.scene(&font);
        crate::svg::render(&sc, sc.width.ceil(), sc.height.ceil())
    }

    /// Write the SVG to `path` (atomically).
    pub fn write_svg(&self, path: impl AsRef<Path>) -> Result<(), PlotError> {
        write_atomic(path.as_ref(), self.to_svg_string().as_bytes())
    }

    /// The drawing as a PNG of `width`×`height` px: laid out again for
    /// the canvas's shape ([`Drawing::fit`]), scaled to fit and centred.
    pub fn to_png(&self, width: u32, height: u32) -> Result<Vec<u8>, PlotError> {
        crate::png::check_size(width, height)?;
        let font = Font::embedded();
        let sc = self.fit(width, height).scene(&font);
        crate::png::render(&sc, &font, width, height)
    }

    /// Write a PNG of `width`×`height` px to `path` (atomically).
    pub fn write_png(
        &self,
        path: impl AsRef<Path>,
        width: u32,
        height: u32,
    ) -> Result<(), PlotError> {
        let png = self.to_png(width, height)?;
        write_atomic(path.as_ref(), &png)
    }
}

fn translate(item: &Item, dx: f32, dy: f32) -> Item {
    let t = |p: Pt| Pt::new(p.x + dx, p.y + dy);
    match item {
        Item::Path {
            segs,
            fill,
            stroke,
            opacity,
        } => Item::Path {
            segs: segs
                .iter()
                .map(|s| match *s {
                    Seg::Move(p) => Seg::Move(t(p)),
                    Seg::Line(p) => Seg::Line(t(p)),
                    Seg::Quad(c, p) => Seg::Quad(t(c), t(p)),
                    Seg::Close => Seg::Close,
                })
                .collect(),
            fill: *fill,
            stroke: *stroke,
            opacity: *opacity,
        },
        Item::Text {
            at,
            text,
            size,
            anchor,
            color,
            vertical,
        } => Item::Text {
            at: t(*at),
            text: text.clone(),
            size: *size,
            anchor: *anchor,
            color: *color,
            vertical: *vertical,
        },
        other => other.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exit_points_are_on_the_box() {
        let b = BoxRect {
            x: 0.0,
            y: 0.0,
            w: 40.0,
            h: 20.0,
        };
        let c = Pt::new(20.0, 10.0);
        for to in [
            Pt::new(100.0, 10.0),
            Pt::new(20.0, -50.0),
            Pt::new(-30.0, 40.0),
            Pt::new(60.0, 60.0),
        ] {
            let p = exit_point(&b, c, to);
            assert!(b.on_boundary(p.x, p.y, 0.01), "{p:?}");
        }
        let p = exit_point(&b, Pt::new(5.0, 5.0), Pt::new(100.0, 5.0));
        assert!((p.x - 40.0).abs() < 1e-4 && (p.y - 5.0).abs() < 1e-4);
    }

    #[test]
    fn segment_distances() {
        let p = |x, y| Pt::new(x, y);
        // Parallel, 3 apart; crossing; end to end (3-4-5).
        assert!(
            (segment_distance(p(0.0, 0.0), p(10.0, 0.0), p(2.0, 3.0), p(8.0, 3.0)) - 3.0).abs()
                < 1e-6
        );
        assert_eq!(
            segment_distance(p(0.0, 0.0), p(10.0, 10.0), p(0.0, 10.0), p(10.0, 0.0)),
            0.0
        );
        assert!(
            (segment_distance(p(0.0, 0.0), p(1.0, 0.0), p(4.0, 4.0), p(9.0, 4.0)) - 5.0).abs()
                < 1e-6
        );
    }

    #[test]
    fn ends_of_bonds_at_one_junction_move_apart() {
        // A junction box of 28 px at the origin with bonds to the right and
        // 30° below: the strokes at the junction start 7 px apart.
        let out = |deg: f32| {
            let (s, c) = deg.to_radians().sin_cos();
            let r = 14.0 / c.max(s);
            (Pt::new(r * c, r * s), Pt::new(120.0 * c, 120.0 * s))
        };
        let mut ends = vec![out(0.0), out(30.0)];
        let strokes = [Some(End::Tail), Some(End::Tail)];
        let near = |e: &[(Pt, Pt)]| {
            min_distance(
                &marks_near(e[0].0, e[0].1, strokes[0], false),
                &marks_near(e[1].0, e[1].1, strokes[1], false),
            )
        };
        assert!(near(&ends) < CLEARANCE);
        clear_ends(&mut ends, &strokes, &[(0, 1), (0, 2)], 3);
        assert!(near(&ends) >= CLEARANCE, "{}", near(&ends));
        // Moved back along their own lines, by at most MAX_RETREAT.
        for (k, deg) in [0.0f32, 30.0].into_iter().enumerate() {
            let (a, _) = ends[k];
            let (a0, _) = out(deg);
            let back = (a.x - a0.x).hypot(a.y - a0.y);
            assert!(back > 0.0 && back <= MAX_RETREAT + 1e-3);
            let (s, c) = deg.to_radians().sin_cos();
            assert!((a.x * s - a.y * c).abs() < 1e-3);
        }
        // Bonds on top of each other cannot be separated: they stop after
        // MAX_RETREAT instead of going on.
        let mut ends = vec![out(0.0), out(0.0)];
        clear_ends(&mut ends, &strokes, &[(0, 1), (0, 1)], 2);
        let back = ends[0].0.x - out(0.0).0.x;
        assert!((back - MAX_RETREAT).abs() < 1e-3, "{back}");
    }
}
