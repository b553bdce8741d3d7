//! The colours of the plots and gauges, one list for the app's panels and the figures, so a
//! figure reads like the screen. Plain sRGB triples: each side turns them into its drawing
//! library's colour (egui's `Color32`, plotters' `RGBColor`).

/// A colour as 8-bit sRGB red, green, blue.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Rgb(pub u8, pub u8, pub u8);

/// Swing, boom, stick: the joints' colours in every plot and gauge.
pub const JOINTS: [Rgb; 3] = [Rgb(70, 150, 255), Rgb(255, 150, 40), Rgb(80, 200, 90)];
/// The available pump flow, and k = k1 k2.
pub const AVAILABLE: Rgb = Rgb(20, 20, 20);
/// Line 2's demand, swing + stick.
pub const LINE2: Rgb = Rgb(130, 60, 160);
/// k1, the availability factor of the scaling (eqs. 3.8–3.11).
pub const K1: Rgb = Rgb(40, 120, 220);
/// k2, the priority factor of the scaling (eqs. 3.8–3.11).
pub const K2: Rgb = Rgb(230, 130, 0);
/// The tip-over margin.
pub const TIP: Rgb = Rgb(140, 60, 170);
/// The playback cursor.
pub const CURSOR: Rgb = Rgb(200, 0, 120);
/// Pump pressures.
pub const PRESSURE: Rgb = Rgb(190, 40, 40);
/// A limit that is exceeded (λ above 1, a failed check).
pub const BAD: Rgb = Rgb(220, 40, 40);
/// A limit that holds (λ = 1).
pub const GOOD: Rgb = Rgb(0, 130, 0);
/// A limit line: the main relief, the least tip margin allowed.
pub const LIMIT: Rgb = Rgb(60, 60, 60);
/// A warning short of a failure.
pub const WARN: Rgb = Rgb(230, 140, 0);
/// Clearance to the work cell.
pub const CLEARANCE: Rgb = Rgb(190, 70, 20);
