//! `aaslip reproduce --quick` as CI runs it: every figure and a report computed from the data,
//! and a second run that reuses the stored results.

use std::path::Path;

mod common;

fn reproduce(out: &Path) -> (String, String) {
    let o = common::aaslip()
        .args(["reproduce", "--quick", "--jobs", "2", "--out"])
        .arg(out)
        .output()
        .unwrap();
    let (stdout, stderr) = (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    );
    assert!(o.status.success(), "{stdout}\n{stderr}");
    (stdout, stderr)
}

/// Distinct colours of a PNG.
fn png_colours(path: &Path) -> usize {
    let decoder = png::Decoder::new(std::fs::File::open(path).unwrap());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    let colours: std::collections::HashSet<&[u8]> = buf[..info.buffer_size()].chunks(channels).collect();
    colours.len()
}

#[test]
fn quick_reproduction_writes_figures_and_a_checked_report() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("repro");
    let (_, first_log) = reproduce(&out);
    assert!(
        first_log.contains("cold starts"),
        "progress is shown: {first_log}"
    );

    let report = std::fs::read_to_string(out.join("REPORT.md")).unwrap();
    assert!(report.contains("## The paper's claims beside the data"));
    assert!(!report.contains("Figures that could not be drawn"), "{report}");
    for fig in ["fig1", "fig3", "fig4", "fig5a", "fig5b", "fig5c", "fig6"] {
        assert!(
            report.contains(&format!("![{fig}]({fig}.png)")),
            "report shows {fig}"
        );
        let png = out.join(format!("{fig}.png"));
        assert!(png_colours(&png) > 20, "{fig}.png shows data");
        let svg = std::fs::read_to_string(out.join(format!("{fig}.svg"))).unwrap();
        assert!(
            svg.contains("<svg") && svg.contains("<text") && svg.contains("<poly"),
            "{fig}.svg"
        );
    }
    // One verdict per claim row, each computed (yes/no/n/a), and the claims the issue lists.
    let claims: Vec<&str> = report
        .lines()
        .skip_while(|l| !l.starts_with("| Figure |"))
        .skip(2)
        .take_while(|l| l.starts_with('|'))
        .collect();
    assert!(claims.len() >= 12, "{}", claims.join("\n"));
    for row in &claims {
        let verdict = row.trim_end_matches('|').rsplit('|').next().unwrap().trim();
        assert!(["yes", "no", "n/a"].contains(&verdict), "{row}");
    }
    for needle in [
        "peak U =",
        "U > 5 %",
        "outside the band",
        "smallest utility",
        "rank correlation",
        "touchdown leg length",
    ] {
        assert!(report.contains(needle), "report states `{needle}`");
    }
    assert!(report.contains("## Failures and disagreements"));
    // Issue 10's sections, and located apex heights to four decimals.
    for heading in [
        "## Fig. 6: the ridge (not in the paper)",
        "## Sensitivities: is apex height the dominant parameter?",
        "## Local optima",
        "## Where our numbers differ from the paper's",
    ] {
        assert!(report.contains(heading), "report has `{heading}`");
    }
    let peak = report.lines().find(|l| l.contains("peak U =")).unwrap();
    let h = peak.split("at h = ").nth(1).unwrap().split(' ').next().unwrap();
    assert!(
        h.len() == 6 && h.starts_with("0.") && h.parse::<f64>().is_ok(),
        "{peak}"
    );
    assert!(peak.contains("(located)"), "reproduce refines by default: {peak}");
    let smallest = report.lines().find(|l| l.contains("smallest utility")).unwrap();
    assert!(
        smallest.trim_end().ends_with("| yes |"),
        "utility is never negative: {smallest}"
    );

    // The second run computes nothing and writes the same report apart from timings and the
    // computed/reused counts.
    let (_, second_log) = reproduce(&out);
    assert!(!second_log.contains("cold starts:"), "{second_log}");
    assert_eq!(
        second_log.matches("already done, 0 to do").count(),
        5,
        "{second_log}"
    );
    let again = std::fs::read_to_string(out.join("REPORT.md")).unwrap();
    let strip = |r: &str| -> Vec<String> {
        r.lines()
            .filter(|l| !l.contains("Total time"))
            .map(|l| l.split(" points (").next().unwrap().to_string())
            .collect()
    };
    assert_eq!(strip(&report), strip(&again));
}
