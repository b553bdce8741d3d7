//! `hydroplan --screenshot` under Xvfb with Mesa's software Vulkan (lavapipe): the real window
//! renders the scene and the panels, and the PNG shows the machine. The binary runs copied
//! alone into an empty folder, with a bundled preset by name, as an installed program does.

// The app (Bevy) is behind the default `gui` feature.
#![cfg(feature = "gui")]

use crate::common;

use std::process::Command;
use std::time::{Duration, Instant};

/// Machine yellow (URDF `cat_yellow` 0.95 0.72 0.08, lit and tone-mapped, e.g. 227 188 96 in
/// light and 153 125 62 in shade): r > g > b, far from grey; the panels' orange (255 150 40)
/// and the trail's orange-red are further from green.
fn is_machine_yellow(p: &[u8]) -> bool {
    let (r, g, b) = (i32::from(p[0]), i32::from(p[1]), i32::from(p[2]));
    r > 110 && r - b > 70 && g - b > 45 && (10..80).contains(&(r - g))
}

#[test]
fn screenshot_shows_the_machine_and_the_panels() {
    let dir = common::Scratch::new("shot");
    let png = dir.join("shot.png");
    let exe = dir.lone_binary();
    let mut child = Command::new("xvfb-run")
        .current_dir(&dir)
        .args(["-a", "-s", "-screen 0 1280x800x24"])
        .arg(&exe)
        .arg("--screenshot")
        .arg(&png)
        .arg("--preset")
        .arg("example1_pick_and_place")
        .args(["--at", "6"])
        .env("HYDROPLAN_STATE_DIR", dir.join("state"))
        .env("WGPU_BACKEND", "vulkan")
        .spawn()
        .expect("xvfb-run is needed for this test (apt-get install xvfb xauth mesa-vulkan-drivers)");
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > Duration::from_secs(600) {
            let _ = child.kill();
            panic!("the screenshot run did not finish in 10 min");
        }
        std::thread::sleep(Duration::from_millis(200));
    };
    assert!(status.success(), "hydroplan --screenshot failed: {status}");
    let decoder = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(&png).expect("the PNG was written"),
    ));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), (1280, 800));
    let channels = info.line_size / info.width as usize;
    assert!(channels >= 3);
    let px = |x: u32, y: u32| {
        let i = y as usize * info.line_size + x as usize * channels;
        &buf[i..i + 3]
    };
    // Not blank: many distinct colours.
    let mut colours = std::collections::HashSet::new();
    for y in (0..info.height).step_by(4) {
        for x in (0..info.width).step_by(4) {
            colours.insert(px(x, y).to_vec());
        }
    }
    assert!(colours.len() > 200, "only {} distinct colours: blank?", colours.len());
    // The machine: machine-yellow pixels in the 3D view between the side panels, above the plots.
    let mut yellow = 0;
    for y in 0..500 {
        for x in 360..900 {
            if is_machine_yellow(px(x, y)) {
                yellow += 1;
            }
        }
    }
    assert!(yellow > 1500, "only {yellow} machine-yellow pixels in the 3D view");
}
