//! Helpers the report crate's tests share, its own and the integration
//! tests alike: whether a process has ended, and a PDF small enough to
//! write by hand. Compiled only with the `test-hooks` feature, which every
//! test build of the crate has.

use std::time::{Duration, Instant};

/// Whether process `pid` ends within `within` (a killed process dies when
/// it is next scheduled): it is gone, or a zombie that its new parent has
/// not reaped yet.
pub fn process_ends(pid: &str, within: Duration) -> bool {
    let ended = || match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        Err(_) => true,
        // The state follows the parenthesized command name.
        Ok(stat) => stat
            .rsplit_once(") ")
            .is_some_and(|(_, rest)| rest.starts_with('Z')),
    };
    let start = Instant::now();
    while !ended() {
        if start.elapsed() > within {
            return false;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    true
}

/// A one-page PDF of the shape Chromium writes (a classic cross-reference
/// table), with a document information dictionary holding `title` when one
/// is given (object 1, named by the trailer's `/Info`).
pub fn tiny_pdf(title: Option<&str>) -> Vec<u8> {
    let info = title.map(|t| format!("<</Title ({t})>>"));
    let catalog = 1 + usize::from(info.is_some());
    let info_entry = if info.is_some() { "\n/Info 1 0 R" } else { "" };
    let objects: Vec<String> = info
        .into_iter()
        .chain([
            format!("<</Type /Catalog /Pages {} 0 R>>", catalog + 1),
            format!("<</Type /Pages /Kids [{} 0 R] /Count 1>>", catalog + 2),
            format!(
                "<</Type /Page /Parent {} 0 R /MediaBox [0 0 595 842]>>",
                catalog + 1
            ),
        ])
        .collect();
    let mut pdf = b"%PDF-1.4\n".to_vec();
    let mut offsets = Vec::new();
    for (i, o) in objects.iter().enumerate() {
        offsets.push(pdf.len());
        pdf.extend_from_slice(format!("{} 0 obj\n{o}\nendobj\n", i + 1).as_bytes());
    }
    let xref = pdf.len();
    let size = objects.len() + 1;
    pdf.extend_from_slice(format!("xref\n0 {size}\n0000000000 65535 f \n").as_bytes());
    for o in offsets {
        pdf.extend_from_slice(format!("{o:010} 00000 n \n").as_bytes());
    }
    pdf.extend_from_slice(
        format!(
            "trailer\n<</Size {size}\n/Root {catalog} 0 R{info_entry}>>\nstartxref\n{xref}\n%%EOF\n"
        )
        .as_bytes(),
    );
    pdf
}
