//! Pictures of the arm itself: a stick-figure strip and an animated SVG.
//!
//! Both are plain SVG written as strings (no plotting library needed: the
//! arm is two lines and three circles). The animation uses SMIL
//! `<animateTransform>`: link 1 rotates by `q1` about the shoulder and link 2,
//! nested inside it, by `q2` about the elbow, so the drawing is the course's
//! forward kinematics exactly (`q = 0` points up, SVG rotation is clockwise
//! on screen like `x = l sin q`, `y = l cos q` with `y` up).
//!
//! An animation carries its own pause button and a small script behind it
//! (a page cannot reach into an SVG it shows, so the SVG controls itself when
//! embedded as an `<object>`); when the reader asks for reduced motion it
//! starts paused at its first frame. [`animation`] pairs it with a strip of
//! frames, which print shows instead.

use std::fmt::Write;

use crate::exhibits::plot;
use rlbook::pendulum::DoubleLink;

/// Colour of the simulated arm (Okabe–Ito blue, as palette colour 1 of the plots).
const ARM: &str = "#0072B2";
/// Colour of the reference arm (the DMP rollout).
const REFERENCE: &str = "#9a9a9a";
/// Colour of the reference tip path.
const TRACE: &str = "#D55E00";

/// Panels per row of the strip (the book shows figures at column width).
pub const STRIP_ROW: usize = 5;

/// Frames of the strip that stands for an animation in print: two rows.
pub const PRINT_FRAMES: usize = 2 * STRIP_ROW;

/// What an animation says about its clock, after its duration ("3.00 s").
pub const TIME_NOTE: &str = "in real time, looping";

/// Id of the pause button inside an animation's SVG.
pub const PAUSE_BUTTON: &str = "pause";

/// An arm pose at one instant: joint angles `[q1, q2]`, rad.
type Pose = [f64; 2];

/// How an arm is drawn: colour, stroke width in metres, dashed (the reference) or solid with joints.
#[derive(Clone, Copy)]
struct Pen {
    colour: &'static str,
    width: f64,
    dashed: bool,
}

const ARM_PEN: Pen = Pen {
    colour: ARM,
    width: 0.08,
    dashed: false,
};
const REFERENCE_PEN: Pen = Pen {
    colour: REFERENCE,
    width: 0.06,
    dashed: true,
};

impl Pen {
    /// The stroke attributes.
    fn stroke(&self) -> String {
        let (colour, width) = (self.colour, self.width);
        let mut s =
            format!("stroke=\"{colour}\" stroke-width=\"{width}\" stroke-linecap=\"round\"");
        if self.dashed {
            s += &format!(
                " stroke-dasharray=\"{:.3} {:.3}\"",
                2.0 * width,
                1.5 * width
            );
        }
        s
    }

    /// A joint marker at the local origin (none for the dashed reference).
    fn joint(&self) -> String {
        if self.dashed {
            String::new()
        } else {
            format!(
                "<circle r=\"{:.3}\" fill=\"{}\"/>",
                1.2 * self.width,
                self.colour
            )
        }
    }
}

fn pose(q: &[Vec<f64>], k: usize) -> Pose {
    [q[0][k], q[1][k]]
}

/// The arm at `p` as an SVG polyline in metres (`y` down on screen).
fn static_arm(out: &mut String, arm: &DoubleLink, p: Pose, pen: Pen) {
    let [x1, x2] = arm.forward_kinematics(&nalgebra::Vector2::new(p[0], p[1]));
    let _ = write!(
        out,
        "<polyline points=\"0,0 {:.4},{:.4} {:.4},{:.4}\" fill=\"none\" {} \
         stroke-linejoin=\"round\"/>",
        x1[0],
        -x1[1],
        x2[0],
        -x2[1],
        pen.stroke()
    );
    for x in [x1, x2] {
        let _ = write!(
            out,
            "<g transform=\"translate({:.4},{:.4})\">{}</g>",
            x[0],
            -x[1],
            pen.joint()
        );
    }
}

/// A strip of `n_frames` stick figures of the arm at evenly spaced samples,
/// side by side in rows of at most [`STRIP_ROW`], each labelled with its
/// time: the simulated arm (solid) over the reference (dashed grey) when one
/// is given. `q[j][k]` is joint `j` at `t[k]`. As wide as the plots, with
/// their text size; the caption is the page's. Returns the SVG document.
pub fn strip_svg(
    arm: &DoubleLink,
    t: &[f64],
    q: &[Vec<f64>],
    q_ref: Option<&[Vec<f64>]>,
    n_frames: usize,
) -> String {
    let n = t.len().min(q.first().map_or(0, Vec::len));
    let n_frames = n_frames.clamp(1, n.max(1));
    let reach = arm.length[0] + arm.length[1];
    let per_row = n_frames.min(STRIP_ROW);
    let rows = n_frames.div_ceil(per_row);
    let width = f64::from(plot::WIDTH);
    let panel = width / per_row as f64;
    // px per metre: the arm's full reach either way fills a panel, less a margin.
    let scale = (panel - PANEL_MARGIN) / (2.0 * reach);
    let text = plot::TEXT_PX;
    let (top, label_h) = (4.0, text + 10.0);
    let row_h = panel + label_h;
    let legend_h = text + 16.0;
    let height = top + row_h * rows as f64 + legend_h;
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width:.0}\" height=\"{height:.0}\" \
         viewBox=\"0 0 {width:.0} {height:.0}\" font-family=\"sans-serif\" font-size=\"{text}\">\
         <rect width=\"100%\" height=\"100%\" fill=\"white\"/>"
    );
    if n == 0 {
        s.push_str("</svg>");
        return s;
    }
    for i in 0..n_frames {
        let k = if n_frames == 1 {
            0
        } else {
            i * (n - 1) / (n_frames - 1)
        };
        let (row, col) = (i / per_row, i % per_row);
        let y0 = top + row_h * row as f64;
        let cx = panel * (col as f64 + 0.5);
        let cy = y0 + panel / 2.0;
        let _ = write!(
            s,
            "<rect x=\"{:.1}\" y=\"{y0:.1}\" width=\"{:.1}\" height=\"{:.1}\" fill=\"none\" \
             stroke=\"#dddddd\"/>",
            panel * col as f64 + 2.0,
            panel - 4.0,
            panel - 4.0
        );
        let _ = write!(
            s,
            "<g transform=\"translate({cx:.1},{cy:.1}) scale({scale:.3})\">\
             <line x1=\"-0.3\" y1=\"0\" x2=\"0.3\" y2=\"0\" stroke=\"#444444\" stroke-width=\"0.05\"/>"
        );
        if let Some(r) = q_ref.filter(|r| r.len() >= 2 && r[0].len() > k && r[1].len() > k) {
            static_arm(&mut s, arm, pose(r, k), REFERENCE_PEN);
        }
        static_arm(&mut s, arm, pose(q, k), ARM_PEN);
        let _ = write!(
            s,
            "<circle r=\"0.08\" fill=\"#444444\"/></g>\
             <text x=\"{cx:.1}\" y=\"{:.1}\" text-anchor=\"middle\">t = {:.2} s</text>",
            y0 + panel + text,
            t[k]
        );
    }
    let legend_y = top + row_h * rows as f64 + legend_h / 2.0;
    let _ = write!(
        s,
        "<line x1=\"10\" y1=\"{y:.1}\" x2=\"36\" y2=\"{y:.1}\" stroke=\"{ARM}\" stroke-width=\"3\"/>\
         <text x=\"44\" y=\"{ty:.1}\">simulated arm</text>",
        y = legend_y,
        ty = legend_y + text / 3.0
    );
    if q_ref.is_some() {
        let _ = write!(
            s,
            "<line x1=\"200\" y1=\"{y:.1}\" x2=\"226\" y2=\"{y:.1}\" stroke=\"{REFERENCE}\" \
             stroke-width=\"2\" stroke-dasharray=\"5 4\"/>\
             <text x=\"234\" y=\"{ty:.1}\">DMP reference</text>",
            y = legend_y,
            ty = legend_y + text / 3.0
        );
    }
    s.push_str("</svg>");
    s
}

/// Room around the arm in a strip's panel, px.
const PANEL_MARGIN: f64 = 10.0;

/// `values` of a rotation animation: angles in degrees, `;`-separated.
fn degrees(q: &[f64], frames: &[usize]) -> String {
    frames
        .iter()
        .map(|&k| format!("{:.2}", q[k].to_degrees()))
        .collect::<Vec<_>>()
        .join(";")
}

/// One animated arm: link 1 rotated by `q1`, link 2 nested and rotated by `q2`.
fn animated_arm(
    out: &mut String,
    arm: &DoubleLink,
    q: &[Vec<f64>],
    frames: &[usize],
    dur: f64,
    pen: Pen,
) {
    let [l1, l2] = arm.length;
    let anim = |values: String| {
        format!(
            "<animateTransform attributeName=\"transform\" type=\"rotate\" values=\"{values}\" \
             dur=\"{dur:.3}s\" repeatCount=\"indefinite\"/>"
        )
    };
    let (style, joint) = (pen.stroke(), pen.joint());
    let _ = write!(
        out,
        "<g>{}<line x1=\"0\" y1=\"0\" x2=\"0\" y2=\"{:.4}\" {style}/>\
         <g transform=\"translate(0,{:.4})\"><g>{}<line x1=\"0\" y1=\"0\" x2=\"0\" y2=\"{:.4}\" {style}/>\
         <g transform=\"translate(0,{:.4})\">{joint}</g></g>{joint}</g></g>",
        anim(degrees(&q[0], frames)),
        -l1,
        -l1,
        anim(degrees(&q[1], frames)),
        -l2,
        -l2
    );
}

/// An animation of the arm and its stand-in for print.
pub struct Animation {
    /// The animated SVG, with its pause button.
    pub svg: String,
    /// A strip of [`PRINT_FRAMES`] frames of the same motion.
    pub frames: String,
}

/// [`animation_svg`] and, for print, a [`strip_svg`] of the same motion
/// with [`PRINT_FRAMES`] frames.
pub fn animation(
    arm: &DoubleLink,
    t: &[f64],
    q: &[Vec<f64>],
    q_ref: Option<&[Vec<f64>]>,
    fps: f64,
) -> Animation {
    Animation {
        svg: animation_svg(arm, t, q, q_ref, fps),
        frames: strip_svg(arm, t, q, q_ref, PRINT_FRAMES),
    }
}

/// The pause button (top right, hidden until the script shows it: without
/// scripts, as an `<img>`, the animation just plays) and its script. With
/// `prefers-reduced-motion: reduce` the animation is paused at its start.
fn pause_control(width: f64) -> String {
    let (w, h) = (96.0, 28.0);
    let (x, y) = (width - w - 12.0, 10.0);
    format!(
        "<g id=\"{PAUSE_BUTTON}\" role=\"button\" tabindex=\"0\" aria-pressed=\"false\" \
         aria-label=\"pause the animation\" visibility=\"hidden\" cursor=\"pointer\">\
         <rect x=\"{x}\" y=\"{y}\" width=\"{w}\" height=\"{h}\" rx=\"6\" fill=\"#f2f2f2\" \
         stroke=\"#888888\"/>\
         <text id=\"{PAUSE_BUTTON}-label\" x=\"{tx}\" y=\"{ty}\" \
         text-anchor=\"middle\">pause</text></g>\
         <script><![CDATA[
(() => {{
  const svg = document.documentElement;
  const button = document.getElementById(\"{PAUSE_BUTTON}\");
  const label = document.getElementById(\"{PAUSE_BUTTON}-label\");
  const set = paused => {{
    if (paused) svg.pauseAnimations(); else svg.unpauseAnimations();
    label.textContent = paused ? \"play\" : \"pause\";
    button.setAttribute(\"aria-pressed\", String(paused));
    button.setAttribute(\"aria-label\", (paused ? \"play\" : \"pause\") + \" the animation\");
  }};
  const toggle = () => set(!svg.animationsPaused());
  button.addEventListener(\"click\", toggle);
  button.addEventListener(\"keydown\", e => {{
    if (e.key === \"Enter\" || e.key === \" \") {{ e.preventDefault(); toggle(); }}
  }});
  if (window.matchMedia(\"(prefers-reduced-motion: reduce)\").matches) {{
    svg.setCurrentTime(0);
    set(true);
  }}
  button.setAttribute(\"visibility\", \"visible\");
}})();
]]></script>",
        tx = x + w / 2.0,
        ty = y + 19.0,
    )
}

/// An animated SVG of the arm following `q` (and the reference `q_ref`
/// drawn dashed behind it, with the path of its tip), looping forever in
/// real time, with a pause button (see `pause_control`). Frames are
/// subsampled to about `fps` per second; a bar along the bottom shows the
/// elapsed time. `t` must be uniformly spaced.
pub fn animation_svg(
    arm: &DoubleLink,
    t: &[f64],
    q: &[Vec<f64>],
    q_ref: Option<&[Vec<f64>]>,
    fps: f64,
) -> String {
    let n = t.len().min(q.first().map_or(0, Vec::len));
    let n_q2 = q.get(1).map_or(0, Vec::len);
    let n = n.min(n_q2);
    // As wide as the plots, with their text size: the arm above, the legend,
    // the elapsed time and a time bar underneath.
    let width = f64::from(plot::WIDTH);
    let text = plot::TEXT_PX;
    let reach = arm.length[0] + arm.length[1];
    let arm_h = 300.0;
    let scale = (arm_h - 2.0 * PANEL_MARGIN) / (2.0 * reach);
    let (cx, cy) = (width / 2.0, arm_h / 2.0 + 4.0);
    let row = text + 10.0;
    let (legend_y, time_y) = (arm_h + row / 2.0, arm_h + 2.5 * row);
    let (bar_y, bar_w) = (time_y + row / 2.0, width - 40.0);
    let height = bar_y + 16.0;
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width}\" height=\"{height}\" \
         viewBox=\"0 0 {width} {height}\" font-family=\"sans-serif\" font-size=\"{text}\">\
         <rect width=\"100%\" height=\"100%\" fill=\"white\"/>"
    );
    let dt = (t[n - 1] - t[0]) / (n - 1) as f64;
    let every = ((1.0 / fps) / dt).round().max(1.0) as usize;
    let mut frames: Vec<usize> = (0..n).step_by(every).collect();
    if frames.last() != Some(&(n - 1)) {
        frames.push(n - 1);
    }
    // The animation plays the sampled frames evenly spaced; this keeps it in
    // real time when the last frame is closer than `every` to the one before.
    let dur = dt * every as f64 * (frames.len() - 1) as f64;
    let _ = write!(
        s,
        "<g transform=\"translate({cx},{cy}) scale({scale:.3})\">\
         <line x1=\"-0.4\" y1=\"0\" x2=\"0.4\" y2=\"0\" stroke=\"#444444\" stroke-width=\"0.04\"/>"
    );
    let reference = q_ref.filter(|r| r.len() >= 2 && r[0].len() >= n && r[1].len() >= n);
    if let Some(r) = reference {
        let tip: Vec<String> = frames
            .iter()
            .map(|&k| {
                let [_, x2] = arm.forward_kinematics(&nalgebra::Vector2::new(r[0][k], r[1][k]));
                format!("{:.3},{:.3}", x2[0], -x2[1])
            })
            .collect();
        let _ = write!(
            s,
            "<polyline points=\"{}\" fill=\"none\" stroke=\"{TRACE}\" stroke-width=\"0.015\" \
             opacity=\"0.5\"/>",
            tip.join(" ")
        );
        animated_arm(&mut s, arm, r, &frames, dur, REFERENCE_PEN);
    }
    animated_arm(&mut s, arm, q, &frames, dur, ARM_PEN);
    s.push_str("<circle r=\"0.07\" fill=\"#444444\"/></g>");
    // The legend: a line sample and its text per entry, in one row.
    let mut entries = vec![(
        format!("stroke=\"{ARM}\" stroke-width=\"5\" stroke-linecap=\"round\""),
        "simulated arm",
    )];
    if reference.is_some() {
        entries.push((
            format!("stroke=\"{REFERENCE}\" stroke-width=\"3\" stroke-dasharray=\"7 5\""),
            "DMP reference",
        ));
        entries.push((
            format!("stroke=\"{TRACE}\" stroke-width=\"2\" opacity=\"0.6\""),
            "reference tip",
        ));
    }
    let mut x = 20.0;
    for (stroke, label) in entries {
        let _ = write!(
            s,
            "<line x1=\"{x}\" y1=\"{legend_y}\" x2=\"{}\" y2=\"{legend_y}\" {stroke}/>\
             <text x=\"{}\" y=\"{:.1}\">{label}</text>",
            x + 26.0,
            x + 34.0,
            legend_y + text / 3.0
        );
        x += 34.0 + 0.56 * text * label.len() as f64 + 24.0;
    }
    let _ = write!(
        s,
        "<text x=\"20\" y=\"{time_y:.1}\" fill=\"#555555\">time: {:.2} s {TIME_NOTE}</text>\
         <rect x=\"20\" y=\"{bar_y:.1}\" width=\"{bar_w}\" height=\"6\" fill=\"#eeeeee\"/>\
         <rect x=\"20\" y=\"{bar_y:.1}\" width=\"0\" height=\"6\" fill=\"{ARM}\">\
         <animate attributeName=\"width\" from=\"0\" to=\"{bar_w}\" dur=\"{dur:.3}s\" \
         repeatCount=\"indefinite\"/></rect>",
        t[n - 1] - t[0],
    );
    s.push_str(&pause_control(width));
    s.push_str("</svg>");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strip_has_one_arm_per_frame() {
        let t: Vec<f64> = (0..100).map(|k| k as f64 * 0.01).collect();
        let q = vec![t.iter().map(|x| -3.0 + x).collect(), vec![0.5; 100]];
        let svg = strip_svg(&DoubleLink::COURSE, &t, &q, Some(&q), 10);
        assert_eq!(svg.matches("<polyline").count(), 20);
        assert!(svg.contains(&format!("width=\"{}\"", plot::WIDTH)));
        assert!(svg.contains("t = 0.99 s"));
    }

    #[test]
    fn animation_is_subsampled_and_loops() {
        let t: Vec<f64> = (0..1500).map(|k| 0.002 * (k + 1) as f64).collect();
        let q = vec![vec![-3.0; 1500], vec![0.0; 1500]];
        let svg = animation_svg(&DoubleLink::COURSE, &t, &q, Some(&q), 50.0);
        // Four rotations (two arms, two links) and the progress bar.
        assert_eq!(svg.matches("repeatCount=\"indefinite\"").count(), 5);
        let values = svg.split("values=\"").nth(1).unwrap();
        let n_frames = values.split('"').next().unwrap().split(';').count();
        // 1499 intervals of 2 ms every 10 samples: 150 frames, plus the last.
        assert_eq!(n_frames, 151);
        assert!(svg.len() < 20_000, "{}", svg.len());
        assert!(svg.contains("dur=\"3.000s\""));
        assert!(svg.contains(&format!("id=\"{PAUSE_BUTTON}\"")));
        assert!(svg.contains("prefers-reduced-motion: reduce"));
    }

    #[test]
    fn an_animation_prints_as_a_strip_of_still_frames() {
        let t: Vec<f64> = (0..1500).map(|k| 0.002 * (k + 1) as f64).collect();
        let q = vec![vec![-3.0; 1500], vec![0.0; 1500]];
        let a = animation(&DoubleLink::COURSE, &t, &q, Some(&q), 50.0);
        assert!(!a.frames.contains("<animate"));
        assert!(!a.frames.contains("<script"));
        assert!(a.svg.contains(TIME_NOTE) && !a.frames.contains(TIME_NOTE));
        // Both arms in every frame, and the first and last instants labelled.
        assert_eq!(a.frames.matches("<polyline").count(), 2 * PRINT_FRAMES);
        assert!(a.frames.contains("t = 0.00 s") && a.frames.contains("t = 3.00 s"));
    }
}
