//! PNG figures in the spirit of the paper's: path against the reference, the four errors, the motor
//! speeds, the position error, phi.

use anyhow::{Context, Result, anyhow};
use cosim::observer::Table;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

const FONT_PATHS: [&str; 3] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
];

/// plotters draws text with ab_glyph from a font we hand it: DejaVu Sans from the system.
fn ensure_font() -> Result<()> {
    static LOADED: OnceLock<Result<(), String>> = OnceLock::new();
    LOADED
        .get_or_init(|| {
            let path = FONT_PATHS
                .iter()
                .find(|p| Path::new(p).exists())
                .ok_or("no DejaVuSans.ttf found for the plots: install the Debian package fonts-dejavu-core")?;
            let bytes: &'static [u8] = Box::leak(std::fs::read(path).map_err(|e| e.to_string())?.into_boxed_slice());
            plotters::style::register_font("sans-serif", FontStyle::Normal, bytes)
                .map_err(|_| format!("{path} is not a usable font"))
        })
        .clone()
        .map_err(|e| anyhow!(e))
}

fn err(e: impl std::fmt::Display) -> anyhow::Error {
    anyhow!("plotting: {e}")
}

/// The series labels in a white box with a border, as every figure shows them.
fn draw_legend<'a, DB, CT>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> Result<()>
where
    DB: DrawingBackend + 'a,
    CT: CoordTranslate,
{
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(err)
}

pub struct Series<'a> {
    pub label: &'a str,
    pub x: &'a [f64],
    pub y: &'a [f64],
    pub color: RGBColor,
    pub dashed: bool,
}

pub struct Panel<'a> {
    pub y_label: &'a str,
    pub series: Vec<Series<'a>>,
}

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-9);
    (lo - pad, hi + pad)
}

/// Stacked panels sharing the x axis; `square` makes x and y spans equal (for paths).
pub fn panels(
    path: &Path,
    title: &str,
    x_label: &str,
    panels: &[Panel],
    square: bool,
) -> Result<()> {
    ensure_font()?;
    let height = if square {
        800
    } else {
        260 * panels.len() as u32 + 60
    };
    let root = BitMapBackend::new(path, (900, height)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let root = root.titled(title, ("sans-serif", 22)).map_err(err)?;
    for (area, panel) in root.split_evenly((panels.len(), 1)).iter().zip(panels) {
        let (mut x0, mut x1) = range(panel.series.iter().flat_map(|s| s.x.iter().copied()));
        let (mut y0, mut y1) = range(panel.series.iter().flat_map(|s| s.y.iter().copied()));
        if square {
            let half = (x1 - x0).max(y1 - y0) / 2.0;
            let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
            (x0, x1, y0, y1) = (cx - half, cx + half, cy - half, cy + half);
        }
        let mut chart = ChartBuilder::on(area)
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(panel.y_label)
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(err)?;
        for s in &panel.series {
            let points = s.x.iter().copied().zip(s.y.iter().copied());
            let style = s.color.stroke_width(2);
            let color = s.color;
            if s.dashed {
                chart
                    .draw_series(DashedLineSeries::new(points, 6, 4, style))
                    .map_err(err)?
            } else {
                chart
                    .draw_series(LineSeries::new(points, style))
                    .map_err(err)?
            }
            .label(s.label)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
        }
        if square {
            // The start, as the paper marks it.
            if let Some(s) = panel.series.first()
                && let (Some(&x), Some(&y)) = (s.x.first(), s.y.first())
            {
                chart
                    .draw_series(std::iter::once(Cross::new((x, y), 8, RED.stroke_width(3))))
                    .map_err(err)?
                    .label("start");
            }
        }
        draw_legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
    }
    root.present().map_err(err)?;
    Ok(())
}

/// The five figures of one scenario run; returns the files written.
pub fn scenario_figures(dir: &Path, name: &str, table: &Table) -> Result<Vec<PathBuf>> {
    let c = |n: &str| {
        table
            .column(n)
            .with_context(|| format!("the run did not record {n}"))
    };
    let t = &table.time;
    let (x, y, xr, yr) = (
        c("plant.x")?,
        c("plant.y")?,
        c("controller.x_ref")?,
        c("controller.y_ref")?,
    );
    let errors = [
        c("controller.e_x")?,
        c("controller.e_y")?,
        c("controller.e_psi")?,
        c("controller.e_beta")?,
    ];
    let (w1, w2, c1, c2) = (
        c("controller.motor1_speed")?,
        c("controller.motor2_speed")?,
        c("controller.motor1_speed_cmd")?,
        c("controller.motor2_speed_cmd")?,
    );
    let (pe, phi) = (c("controller.position_error")?, c("plant.phi")?);
    let solid = |label, x, y, color| Series {
        label,
        x,
        y,
        color,
        dashed: false,
    };
    let dashed = |label, x, y, color| Series {
        label,
        x,
        y,
        color,
        dashed: true,
    };
    let file = |suffix: &str| dir.join(format!("{name}_{suffix}.png"));
    let mut written = Vec::new();

    let p = file("path");
    let path_panel = Panel {
        y_label: "y [m]",
        series: vec![
            solid("actual path", &x, &y, BLUE),
            dashed("reference", &xr, &yr, BLACK),
        ],
    };
    panels(&p, &format!("{name}: path"), "x [m]", &[path_panel], true)?;
    written.push(p);

    let p = file("errors");
    let labels = ["e_x [m]", "e_y [m]", "e_psi [rad]", "e_beta [rad]"];
    let error_panels: Vec<Panel> = labels
        .iter()
        .zip(&errors)
        .map(|(l, e)| Panel {
            y_label: l,
            series: vec![solid(l, t, e, BLUE)],
        })
        .collect();
    panels(
        &p,
        &format!("{name}: tracking errors"),
        "t [s]",
        &error_panels,
        false,
    )?;
    written.push(p);

    let p = file("motors");
    let motor_panels = [
        Panel {
            y_label: "motor 1 [rad/s]",
            series: vec![
                solid("limited", t, &w1, BLUE),
                dashed("commanded", t, &c1, RED),
            ],
        },
        Panel {
            y_label: "motor 2 [rad/s]",
            series: vec![
                solid("limited", t, &w2, BLUE),
                dashed("commanded", t, &c2, RED),
            ],
        },
    ];
    panels(
        &p,
        &format!("{name}: motor speeds"),
        "t [s]",
        &motor_panels,
        false,
    )?;
    written.push(p);

    let p = file("position_error");
    let pe_panel = Panel {
        y_label: "hypot(e_x, e_y) [m]",
        series: vec![solid("position error", t, &pe, BLUE)],
    };
    panels(
        &p,
        &format!("{name}: position error"),
        "t [s]",
        &[pe_panel],
        false,
    )?;
    written.push(p);

    let p = file("phi");
    panels(
        &p,
        &format!("{name}: roll angle"),
        "t [s]",
        &[Panel {
            y_label: "phi [rad]",
            series: vec![solid("phi", t, &phi, BLUE)],
        }],
        false,
    )?;
    written.push(p);
    Ok(written)
}

/// Accuracy against cost on log-log axes: error (left axis) and time per step (right axis) over h.
pub fn accuracy_cost(path: &Path, rows: &[(f64, f64, f64)]) -> Result<()> {
    ensure_font()?;
    let root = BitMapBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let span = |v: &mut dyn Iterator<Item = f64>| {
        let (lo, hi) = v.fold((f64::INFINITY, 0.0f64), |(l, h), x| (l.min(x), h.max(x)));
        (lo / 2.0)..(hi * 2.0)
    };
    let hs = span(&mut rows.iter().map(|r| r.0));
    let errors = span(&mut rows.iter().map(|r| r.1.max(1e-16)));
    let times = span(&mut rows.iter().map(|r| r.2));
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "SpherePlant: position error vs DP5(4) reference (tol 1e-12) and time per step",
            ("sans-serif", 20),
        )
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(80)
        .right_y_label_area_size(80)
        .build_cartesian_2d(hs.clone().log_scale(), errors.log_scale())
        .map_err(err)?
        .set_secondary_coord(hs.log_scale(), times.log_scale());
    chart
        .configure_mesh()
        .x_desc("communication step h [s]")
        .y_desc("max position error over 60 s [m]")
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .x_label_formatter(&|v| format!("{v:.0e}"))
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(err)?;
    chart
        .configure_secondary_axes()
        .y_desc("time per step [ns]")
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(err)?;
    chart
        .draw_series(LineSeries::new(
            rows.iter().map(|r| (r.0, r.1.max(1e-16))),
            BLUE.stroke_width(2),
        ))
        .map_err(err)?
        .label("position error")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE));
    chart
        .draw_series(
            rows.iter()
                .map(|r| Circle::new((r.0, r.1.max(1e-16)), 4, BLUE.filled())),
        )
        .map_err(err)?;
    chart
        .draw_secondary_series(LineSeries::new(
            rows.iter().map(|r| (r.0, r.2)),
            RED.stroke_width(2),
        ))
        .map_err(err)?
        .label("time per step (pure Rust)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED));
    draw_legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
    root.present().map_err(err)?;
    Ok(())
}

/// The noise study on log-log axes: per scenario the median steady max position error over the
/// seeds with its 10-90 % band, the noise-free run, and the paper's bound.
pub fn noise_study(path: &Path, summary: &[super::noise::Summary]) -> Result<()> {
    ensure_font()?;
    let root = BitMapBackend::new(path, (900, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let values = summary
        .iter()
        .flat_map(|s| {
            [
                s.max.p10,
                s.max.p90,
                s.noise_free_max,
                super::noise::paper_bound(&s.scenario),
            ]
        })
        .filter(|v| v.is_finite() && *v > 0.0);
    let (lo, hi) = values.fold((f64::INFINITY, 0.0f64), |(l, h), v| (l.min(v), h.max(v)));
    let (hlo, hhi) = summary.iter().fold((f64::INFINITY, 0.0f64), |(l, h), s| {
        (l.min(s.h), h.max(s.h))
    });
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "Steady max position error against the controller period (sigma = 0.1)",
            ("sans-serif", 20),
        )
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(80)
        .build_cartesian_2d(
            ((hlo / 1.5)..(hhi * 1.5)).log_scale(),
            ((lo / 1.5)..(hi * 1.5)).log_scale(),
        )
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("controller period h [s]")
        .y_desc("steady max position error [m]")
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .x_label_formatter(&|v| format!("{v:.0e}"))
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(err)?;
    let mut scenarios: Vec<&str> = summary.iter().map(|s| s.scenario.as_str()).collect();
    scenarios.dedup();
    for (name, color) in scenarios.iter().zip([BLUE, RED]) {
        let rows: Vec<&super::noise::Summary> =
            summary.iter().filter(|s| s.scenario == *name).collect();
        chart
            .draw_series(LineSeries::new(
                rows.iter().map(|r| (r.h, r.max.median)),
                color.stroke_width(2),
            ))
            .map_err(err)?
            .label(format!("{name}: median over seeds, 10-90 % band"))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
        chart
            .draw_series(rows.iter().map(|r| {
                PathElement::new(
                    vec![(r.h, r.max.p10), (r.h, r.max.p90)],
                    color.stroke_width(3),
                )
            }))
            .map_err(err)?;
        chart
            .draw_series(
                rows.iter()
                    .map(|r| Circle::new((r.h, r.max.median), 4, color.filled())),
            )
            .map_err(err)?;
        chart
            .draw_series(DashedLineSeries::new(
                rows.iter().map(|r| (r.h, r.noise_free_max)),
                6,
                4,
                color.stroke_width(1),
            ))
            .map_err(err)?
            .label(format!("{name}: noise-free"))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(1))
            });
        let bound = super::noise::paper_bound(name);
        chart
            .draw_series(DashedLineSeries::new(
                [(hlo / 1.5, bound), (hhi * 1.5, bound)],
                2,
                3,
                color.mix(0.6).stroke_width(2),
            ))
            .map_err(err)?
            .label(format!("{name}: the paper's bound {:.1} cm", bound * 100.0))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.mix(0.6)));
    }
    draw_legend(&mut chart, SeriesLabelPosition::LowerRight)?;
    root.present().map_err(err)?;
    Ok(())
}
