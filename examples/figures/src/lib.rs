//! What the examples of `dpd` share (a crate of its workspace, not published): the output
//! folder option, the CSV tables, the plot (`plot`) and the exit convention; the RDF sweep
//! (`rdf_sweep`, `colloid_rdf`) and the relative-viscosity driver (`viscosity_figure`, over
//! `viscosity`) of the simulated figures; the suspension of resolved discs that
//! `suspension_speed` and the benches time (`filled_discs`); and the timed observers of the
//! end-to-end runs (`runs`). docs/architecture.md, "Figures", says which example uses what.

pub mod colloid_rdf;
pub mod filled_discs;
pub mod plot;
pub mod rdf_sweep;
pub mod runs;
pub mod viscosity;
pub mod viscosity_figure;

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// The output option of every figure.
#[derive(clap::Args, Debug)]
pub struct OutputArgs {
    /// Folder for the CSV and PNG files (created if missing).
    #[arg(long, default_value = "target/figures")]
    pub out: PathBuf,
}

impl OutputArgs {
    /// The path of `file_name` in the output folder, creating the folder.
    pub fn path(&self, file_name: &str) -> Result<PathBuf, String> {
        std::fs::create_dir_all(&self.out)
            .map_err(|e| format!("cannot create {}: {e}", self.out.display()))?;
        Ok(self.out.join(file_name))
    }

    /// Writes the table `header`/`columns` as `STEM.csv` ([`write_csv`]) and `figure` as
    /// `STEM.png`, then prints `lines` and the two paths.
    pub fn write_table_and_figure(
        &self,
        stem: &str,
        header: &[String],
        columns: &[Vec<f64>],
        figure: plot::Figure,
        lines: &[String],
    ) -> Result<(), String> {
        let csv = self.path(&format!("{stem}.csv"))?;
        write_csv(&csv, header, columns)?;
        let png = self.path(&format!("{stem}.png"))?;
        figure.draw(&png)?;
        for line in lines {
            println!("{line}");
        }
        println!("wrote {} and {}", csv.display(), png.display());
        Ok(())
    }
}

/// Writes a table as CSV: the header, then row `i` holds `columns[k][i]` for every column
/// (all columns have the length of the first).
pub fn write_csv(path: &Path, header: &[String], columns: &[Vec<f64>]) -> Result<(), String> {
    let rows = columns.first().map_or(0, Vec::len);
    let rows: Vec<Vec<String>> = (0..rows)
        .map(|row| columns.iter().map(|c| cell(c[row])).collect())
        .collect();
    write_rows(path, header, &rows)
}

/// Writes a table of text cells as CSV: the header, then each row (cells without commas;
/// numbers formatted by [`cell`]).
pub fn write_rows(path: &Path, header: &[String], rows: &[Vec<String>]) -> Result<(), String> {
    let fail = |e: std::io::Error| format!("cannot write {}: {e}", path.display());
    let mut file = BufWriter::new(File::create(path).map_err(fail)?);
    writeln!(file, "{}", header.join(",")).map_err(fail)?;
    for row in rows {
        writeln!(file, "{}", row.join(",")).map_err(fail)?;
    }
    file.flush().map_err(fail)
}

/// A number with six decimals and no trailing zeros (`0.01`, `57.219381`, `12500`): more than
/// the statistics resolve, and a third of the shortest round-trip form's size.
pub fn cell(x: f64) -> String {
    let text = format!("{x:.6}");
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}

/// The examples' exit convention: an error becomes one `error: ...` line on stderr and exit
/// code 1.
pub fn exit(result: Result<(), String>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::FAILURE
        }
    }
}
