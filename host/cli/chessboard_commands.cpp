// `goniocal pattern`, `goniocal chessboard detect`, `goniocal chessboard calibrate` (issue 7).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "chessboard/pattern.h"
#include "cli/commands.h"
#include "io/atomic_file.h"
#include "io/error.h"

namespace goniocal::cli {

namespace {

void add_pattern_command(CLI::App& app, int& exit_code) {
  struct Options {
    std::string output = "board.svg";
    int rows = 5, cols = 6;
    double square_mm = 40.0;
    std::string page = "A3";
    bool pdf = false;
  };
  auto opts = std::make_shared<Options>();
  auto* cmd = app.add_subcommand(
      "pattern",
      "Write the printable improved chessboard: an SVG in millimetres, board.json beside it "
      "(corner ids and positions, origin mark, bars) and optionally a PDF");
  cmd->add_option("-o,--output", opts->output, "SVG file to write (board.json goes beside it)")
      ->capture_default_str();
  cmd->add_option("--rows", opts->rows, "squares along the board's height")->capture_default_str();
  cmd->add_option("--cols", opts->cols, "squares along the board's width (line L runs along it)")
      ->capture_default_str();
  cmd->add_option("--square-mm", opts->square_mm, "side of one square in millimetres")
      ->capture_default_str();
  cmd->add_option("--page", opts->page, "A3, A4 or WIDTHxHEIGHT in mm (turned to fit)")
      ->capture_default_str();
  cmd->add_flag("--pdf", opts->pdf, "also write a PDF beside the SVG");
  cmd->callback([opts, &exit_code] {
    chessboard::ImprovedBoard board{opts->cols, opts->rows, opts->square_mm};
    chessboard::PagedBoard paged =
        chessboard::place_on_page(board, chessboard::parse_page_size(opts->page));
    std::filesystem::path svg = opts->output;
    std::filesystem::path json = svg.parent_path() / (svg.stem().string() + ".json");
    io::write_file_atomically(svg, chessboard::pattern_svg(paged));
    io::write_file_atomically(json, chessboard::pattern_json(paged));
    std::printf("wrote %s and %s", svg.c_str(), json.c_str());
    if (opts->pdf) {
      std::filesystem::path pdf = svg;
      pdf.replace_extension(".pdf");
      io::write_file_atomically(pdf, chessboard::pattern_pdf(paged));
      std::printf(" and %s", pdf.c_str());
    }
    std::printf(" (%dx%d squares of %g mm, %d corners, page %g x %g mm)\n", board.cols, board.rows,
                board.square_mm, board.corner_count(), paged.page_width_mm, paged.page_height_mm);
    exit_code = 0;
  });
}

}  // namespace

void add_chessboard_commands(CLI::App& app, int& exit_code) {
  add_pattern_command(app, exit_code);
}

}  // namespace goniocal::cli
