// PNG plots through gnuplot (the pngcairo terminal of Debian's gnuplot-nox), the one way
// every stage draws a plot: pulmo-circulation's pressures and sweep figures, pulmo-post's
// time series.
#pragma once
#include <string>

namespace pulmo {

// A string as a gnuplot single-quoted literal ('' doubles a quote).
std::string gnuplot_quote(const std::string& text);

struct GnuplotRun {
  std::string what;          // the figure, for messages ("pressures.png")
  std::string folder;        // gnuplot runs here, so relative paths in the script resolve; "" = cwd
  std::string keep_script;   // file name (relative to folder) to keep the script as, rerunnable
                             // there; "" = a temporary file, removed afterwards
  std::string hint;          // what the user may do instead, added to the message on failure
};

// Runs gnuplot on `script`. InputError when gnuplot is not installed (naming the Debian
// package) or when it fails (with gnuplot's own message and `hint`).
void run_gnuplot(const std::string& script, const GnuplotRun& run);

}  // namespace pulmo
