//! The figures a person opens first, from a real run: the test segment's
//! GIF at the camera's resolution with its caption band on top, the route
//! map with its caption band (title, legend, scale bar) below the town, and
//! the steering chart at its size. Their text is the embedded font's,
//! anti-aliased: greys between the ink and the background that the old
//! bitmap font never drew.

use std::path::Path;
use std::process::Command;

use e2e_tests::{bin_dir, SHORT_EXPERIMENT};

/// Pixels of `img` in rows `rows` that are neither the background nor the
/// ink: the anti-aliased edges of glyphs.
fn antialiased(img: &image::RgbImage, rows: std::ops::Range<u32>, background: u8, ink: u8) -> usize {
    let (lo, hi) = (background.min(ink) + 40, background.max(ink) - 40);
    rows.flat_map(|y| (0..img.width()).map(move |x| (x, y)))
        .map(|(x, y)| img.get_pixel(x, y).0)
        .filter(|p| p[0] == p[1] && p[1] == p[2] && (lo..=hi).contains(&p[0]))
        .count()
}

#[test]
fn figures_are_readable() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("short.toml"), SHORT_EXPERIMENT).unwrap();
    let run = dir.path().join("fig");
    let out = Command::new(bin_dir().join("supervisor"))
        .args(["--quiet", "run", "--config"])
        .arg(dir.path().join("short.toml"))
        .arg("--out")
        .arg(&run)
        .output()
        .expect("supervisor run");
    assert!(out.status.success(), "run failed: {}", String::from_utf8_lossy(&out.stderr));
    let open = |name: &str| image::open(run.join(name)).unwrap_or_else(|e| panic!("{name}: {e}")).to_rgb8();

    // The GIF: the camera's 500 x 350, a dark caption band over the top
    // rows with light text ("town2, segment 0: the frozen model drives ...").
    let gif = open("test-segment.gif");
    assert_eq!(gif.dimensions(), (500, 350));
    let caption = antialiased(&gif, 0..20, 0, 255);
    assert!(caption > 50, "{caption} anti-aliased pixels in the GIF's caption band");

    // The route map: the town, then a white band of 78 rows with the
    // caption, the legend and the scale bar.
    let map = open("town2-routes.png");
    let band = antialiased(&map, map.height() - 78..map.height(), 255, 20);
    assert!(band > 100, "{band} anti-aliased pixels in the map's caption band");
    assert!(Path::new(&run.join("town2-steering.svg")).is_file());

    // The steering chart at its size, its axes and segment marks written.
    let chart = open("town2-steering.png");
    assert_eq!(chart.dimensions(), (900, 420));
    let text = antialiased(&chart, 0..chart.height(), 255, 0);
    assert!(text > 300, "{text} anti-aliased pixels on the steering chart");
}
