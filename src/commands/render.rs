//! `bondcell draw` and `bondcell plot`: pictures of models and results.

use std::path::{Path, PathBuf};

use bondcell_plot::{draw, plot_csv, read_csv_file};

use crate::exit::{Failure, Outcome, Status};
use crate::model_file;
use crate::output::OutputSet;

/// Picture formats, as `--format` takes them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// Scalable vector graphics.
    Svg,
    /// A bitmap.
    Png,
}

impl Format {
    /// From `--format`, or from the output file's extension (svg when
    /// there is neither); a `--format` that the extension contradicts, or
    /// an extension of neither, is refused.
    pub fn resolve(flag: Option<Format>, out: Option<&Path>) -> Result<Format, Failure> {
        let ext = out
            .and_then(|p| p.extension())
            .map(|e| e.to_string_lossy().to_lowercase());
        let from_ext = match ext.as_deref() {
            None => None,
            Some("svg") => Some(Format::Svg),
            Some("png") => Some(Format::Png),
            Some(other) if flag.is_none() => {
                return Err(Failure::usage(format!(
                    "bondcell: unknown picture format `.{other}` (svg or png; or give --format)"
                )))
            }
            Some(_) => None,
        };
        match (flag, from_ext) {
            (Some(f), Some(e)) if f != e => Err(Failure::usage(format!(
                "bondcell: --format {} does not apply to `{}`, a .{} file",
                f.extension(),
                out.map(Path::display)
                    .map(|d| d.to_string())
                    .unwrap_or_default(),
                e.extension()
            ))),
            (Some(f), _) => Ok(f),
            (None, e) => Ok(e.unwrap_or(Format::Svg)),
        }
    }

    /// File extension.
    pub fn extension(self) -> &'static str {
        match self {
            Format::Svg => "svg",
            Format::Png => "png",
        }
    }
}

/// `draw MODEL`.
pub fn draw_model(file: &Path, out: Option<&PathBuf>, format: Option<Format>) -> Outcome {
    if file.extension().is_some_and(|e| e == "toml") {
        return draw_vehicle(file, out, format);
    }
    let model = model_file::load(file)?;
    let causality = bondcell_causality::assign(&model.graph);
    let name = file
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "model".into());
    // The model's title line (its leading comment's first sentence), else
    // the file name.
    let title = std::fs::read_to_string(file)
        .ok()
        .and_then(|t| model_title(&t))
        .unwrap_or_else(|| name.clone());
    let drawing = draw(&model.graph, &causality).title(title);
    let format = Format::resolve(format, out.map(PathBuf::as_path))?;
    let out = out
        .cloned()
        .unwrap_or_else(|| PathBuf::from(format!("{name}.{}", format.extension())));
    let bytes = match format {
        Format::Svg => drawing.to_svg_string().into_bytes(),
        Format::Png => drawing
            .to_png(1600, 900)
            .map_err(|e| Failure::usage(format!("bondcell draw: {e}")))?,
    };
    let mut set = OutputSet::new();
    set.add(&out, bytes);
    set.commit("bondcell draw")?;
    eprintln!("{}: drawing written to {}", file.display(), out.display());
    Ok(Status::Ok)
}

/// `bondcell draw vehicles/NAME.toml`: the bond graph a vehicle file
/// builds (road, powertrain, battery), with its causality.
fn draw_vehicle(file: &Path, out: Option<&PathBuf>, format: Option<Format>) -> Outcome {
    let car = bondcell_spec::load_vehicle(file, &[])
        .map_err(|e| Failure::usage(format!("{e}")))?
        .spec;
    let graph = bondcell_vehicle::powertrain(&car)
        .map_err(|e| Failure::model(format!("bondcell draw: {e}")))?;
    let causality = bondcell_causality::assign(&graph);
    let name = file
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "vehicle".into());
    let drawing = draw(&graph, &causality).title(car.name.clone());
    let format = Format::resolve(format, out.map(PathBuf::as_path))?;
    let out = out
        .cloned()
        .unwrap_or_else(|| PathBuf::from(format!("{name}.{}", format.extension())));
    let bytes = match format {
        Format::Svg => drawing.to_svg_string().into_bytes(),
        Format::Png => drawing
            .to_png(1600, 900)
            .map_err(|e| Failure::usage(format!("bondcell draw: {e}")))?,
    };
    let mut set = OutputSet::new();
    set.add(&out, bytes);
    set.commit("bondcell draw")?;
    eprintln!("{}: drawing written to {}", file.display(), out.display());
    Ok(Status::Ok)
}

/// Longest title taken whole from a model's comment (characters).
const TITLE_MAX: usize = 80;

/// The title line of a model file: the first sentence of its leading
/// comment block (`# …` lines before the first blank comment line or
/// statement), cut at the last `, ` (else the last space, with `…`)
/// within [`TITLE_MAX`] characters when longer. A sentence ends at `. ` before a capital letter (`Fig. 3`,
/// `et al. (2005)` do not end one) or at the block's end.
pub fn model_title(text: &str) -> Option<String> {
    let mut block = String::new();
    for line in text.lines() {
        let Some(c) = line.trim_start().strip_prefix('#') else {
            break;
        };
        let c = c.trim();
        if c.is_empty() {
            if block.is_empty() {
                continue;
            }
            break;
        }
        if !block.is_empty() {
            block.push(' ');
        }
        block.push_str(c);
    }
    let chars: Vec<char> = block.chars().collect();
    let mut end = chars.len();
    for k in 0..chars.len().saturating_sub(2) {
        if chars[k] == '.' && chars[k + 1] == ' ' && chars[k + 2].is_uppercase() {
            end = k + 1;
            break;
        }
    }
    let mut title: String = chars[..end].iter().collect();
    if title.chars().count() > TITLE_MAX {
        let head: String = title.chars().take(TITLE_MAX).collect();
        title = match (head.rfind(", "), head.rfind(' ')) {
            (Some(i), _) => head[..i].to_string(),
            (None, Some(i)) => format!("{}…", head[..i].trim_end()),
            (None, None) => format!("{head}…"),
        };
    }
    let title = title.trim().to_string();
    (!title.is_empty()).then_some(title)
}

/// `plot FILE.csv --x t --y a,b`.
pub fn plot(
    file: &Path,
    x: &str,
    ys: &str,
    out: Option<&PathBuf>,
    format: Option<Format>,
) -> Outcome {
    let table = read_csv_file(file).map_err(|e| Failure::usage(format!("bondcell plot: {e}")))?;
    let ys: Vec<&str> = ys
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .collect();
    if ys.is_empty() {
        return Err(Failure::usage(
            "bondcell plot: name at least one column with --y",
        ));
    }
    let figure =
        plot_csv(&table, x, &ys).map_err(|e| Failure::usage(format!("bondcell plot: {e}")))?;
    let format = Format::resolve(format, out.map(PathBuf::as_path))?;
    let stem = file
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "plot".into());
    let out = out
        .cloned()
        .unwrap_or_else(|| PathBuf::from(format!("{stem}.{}", format.extension())));
    let bytes = match format {
        Format::Svg => figure.to_svg_string().map(String::into_bytes),
        Format::Png => figure.to_png(1200, 800),
    }
    .map_err(|e| Failure::usage(format!("bondcell plot: {e}")))?;
    let mut set = OutputSet::new();
    set.add(&out, bytes);
    set.commit("bondcell plot")?;
    eprintln!("{}: plot written to {}", file.display(), out.display());
    Ok(Status::Ok)
}

#[cfg(test)]
mod tests {
    use super::model_title;

    #[test]
    fn a_drawing_takes_its_title_from_the_model_s_title_line() {
        let fig3 = "# Fig. 3 and Table I of Filippa et al. (2005): the powertrain on a simple\n# road. Eq. (1): p1' = e(PWT)/r_w.\n#\n# More.\nSe Se2 = 1\n";
        assert_eq!(
            model_title(fig3).as_deref(),
            Some("Fig. 3 and Table I of Filippa et al. (2005): the powertrain on a simple road.")
        );
        let fig9 = "# Fig. 9 of Filippa et al. (2005): the extended test cell, with the dc\n# motor/generator of Fig. 8(b) and a compliant shaft between the powertrain\n# and the cell.\n#\n";
        assert_eq!(
            model_title(fig9).as_deref(),
            Some("Fig. 9 of Filippa et al. (2005): the extended test cell")
        );
        assert_eq!(model_title("Se Se1 = 1\n"), None);
        assert_eq!(
            model_title("#\n#   \n# A cell\n").as_deref(),
            Some("A cell")
        );
    }
}
