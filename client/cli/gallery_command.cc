// eddy gallery --out DIR: the figures of the lecture eddy grew out of
// (CS5643, "ODEs and procedural turbulence"), made with real server calls,
// and DIR/index.html showing each with the commands that made it.
//
// Every picture is made by an eddy command line run in-process through the
// same dispatcher as the shell's (RunCli), so the command printed under a
// picture is by construction the one that made it. A figure that needs
// several commands (create a session, then watch and render it) shows them
// as shell lines, `id=$(eddy session create ...)` capturing an output. The
// two plots drawn from the commands' numbers (RMS speed per band, density
// CV over time) say so in their notes.

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "client/cli/cli.h"
#include "client/cli/commands.h"
#include "client/cli/output.h"
#include "client/cli/samples.h"
#include "client/common/xml_escape.h"
#include "client/render/plot.h"
#include "eddy/v1/fields.pb.h"
#include "eddy/v1/sessions.pb.h"
#include "google/protobuf/util/json_util.h"

namespace eddy::cli {
namespace {

using client::XmlEscape;

// One shell line: `eddy ARGS`, or `NAME=$(eddy ARGS)` when its standard
// output (trimmed) is captured into the shell variable NAME. In ARGS a
// token "$NAME" is an earlier capture, and a token naming a file (it ends
// in .png, .svg or .json and has no '/') is relative to the gallery's
// directory.
struct Line {
  std::vector<std::string> args;
  std::string capture = "";
};

// One picture and the lines that make it.
struct Panel {
  std::string file;  // in DIR
  std::string label;
  std::vector<Line> lines;
  std::string note = "";  // how the picture follows from the lines, when not by --out alone
};

struct Figure {
  std::string anchor;
  std::string title;
  std::string caption;
  std::vector<Panel> panels;
};

bool IsFileToken(const std::string& token) {
  if (token.find('/') != std::string::npos) return false;
  for (const char* ext : {".png", ".svg", ".json"}) {
    if (absl::EndsWith(token, ext)) return true;
  }
  return false;
}

// A token as a POSIX shell reads it back: bare if it has only safe
// characters, "$NAME" double-quoted, anything else single-quoted.
std::string ShellQuote(const std::string& token) {
  if (token.empty()) return "''";
  if (token[0] == '$') return absl::StrCat("\"", token, "\"");
  const bool safe = std::all_of(token.begin(), token.end(), [](unsigned char c) {
    return std::isalnum(c) || std::strchr("_@%+=:,./-", c) != nullptr;
  });
  if (safe) return token;
  std::string quoted = "'";
  for (char c : token) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

std::string ShellLine(const Line& line) {
  std::vector<std::string> words = {"eddy"};
  for (const std::string& a : line.args) words.push_back(ShellQuote(a));
  const std::string command = absl::StrJoin(words, " ");
  return line.capture.empty() ? command : absl::StrCat(line.capture, "=$(", command, ")");
}

// How big the gallery's pictures are.
struct Sizes {
  int picture;  // square pictures (noise, LIC, trails), pixels
  int panel;    // a trajectory panel of --plot-paths
  int plot_width, plot_height;
};

Sizes SizesFor(int size) {
  return {size, std::max(160, size * 3 / 2), std::max(480, 3 * size),
          std::max(280, size + size / 4)};
}

std::string Px(int n) { return absl::StrCat(n); }
std::string Grid(int n) { return absl::StrCat(n, "x", n); }

// One-hot band weights: 1 for band k of n, 0 for the others.
std::string OneHot(int k, int n) {
  std::vector<std::string> w(n, "0");
  w[k] = "1";
  return absl::StrJoin(w, ",");
}

class Gallery {
 public:
  Gallery(CommandContext& ctx, std::string dir, Sizes sizes)
      : ctx_(ctx), dir_(std::move(dir)), sizes_(sizes) {}

  const std::vector<Figure>& figures() const { return figures_; }
  const Sizes& sizes() const { return sizes_; }

  // Runs `line` as `eddy <global flags> ARGS` and returns its standard
  // output; on failure INTERNAL naming the line with the command's error,
  // and last_code() is its exit code.
  absl::StatusOr<std::string> Run(const Line& line) {
    std::vector<std::string> args = GlobalArgs();
    for (const std::string& a : line.args) {
      if (a.size() > 1 && a[0] == '$') {
        auto it = variables_.find(a.substr(1));
        args.push_back(it == variables_.end() ? a : it->second);
      } else {
        args.push_back(IsFileToken(a) ? absl::StrCat(dir_, "/", a) : a);
      }
    }
    std::ostringstream out, err;
    const int code = RunCli(args, out, err);
    if (code != kExitOk) {
      last_code_ = code;
      return absl::InternalError(
          absl::StrCat("gallery: `", ShellLine(line), "` failed (exit ", code, "):\n", err.str()));
    }
    std::string text = out.str();
    if (!line.capture.empty()) {
      variables_[line.capture] = std::string(absl::StripAsciiWhitespace(text));
    }
    return text;
  }

  // Runs every line of `panel` and returns the last one's output.
  absl::StatusOr<std::string> RunPanel(const Panel& panel) {
    std::string last;
    for (const Line& line : panel.lines) {
      absl::StatusOr<std::string> out = Run(line);
      if (!out.ok()) return out.status();
      last = *std::move(out);
    }
    return last;
  }

  void Add(Figure figure) { figures_.push_back(std::move(figure)); }

  // Runs every panel of `figure`, then adds it.
  absl::Status RunAndAdd(Figure figure) {
    for (const Panel& p : figure.panels) {
      if (absl::StatusOr<std::string> out = RunPanel(p); !out.ok()) return out.status();
    }
    Add(std::move(figure));
    return absl::OkStatus();
  }

  std::string Path(const std::string& file) const { return absl::StrCat(dir_, "/", file); }
  int last_code() const { return last_code_; }

 private:
  // The global flags of the gallery's own command line, for each command.
  std::vector<std::string> GlobalArgs() const {
    const GlobalOptions& g = ctx_.globals();
    std::vector<std::string> args = {"--server", g.server, "--timeout", absl::StrCat(g.timeout)};
    for (const auto& [flag, value] :
         {std::pair<const char*, const std::string&>{"--tls-ca", g.security.tls_ca},
          {"--tls-cert", g.security.tls_cert},
          {"--tls-key", g.security.tls_key},
          {"--tls-server-name", g.security.tls_server_name},
          {"--token-file", g.security.token_file}}) {
      if (!value.empty()) args.insert(args.end(), {flag, value});
    }
    return args;
  }

  CommandContext& ctx_;
  const std::string dir_;
  const Sizes sizes_;
  std::vector<Figure> figures_;
  std::map<std::string, std::string> variables_;
  int last_code_ = kExitFailure;
};

// --- 1. integrators on the circle --------------------------------------------

absl::Status IntegratorsFigure(Gallery& g) {
  const std::string panel = Px(g.sizes().panel);
  Figure f{"integrators", "Integrators on the circle",
           "The circle problem (x, y)' = (-y, x) from (1, 0), one panel per integrator, the "
           "exact orbit dashed and each step a dot; each panel prints its one-step area factor "
           "(the Jacobian determinant of the step map). Forward Euler spirals out (1 + h^2 > 1), "
           "backward Euler spirals in (1 / (1 + h^2) < 1), midpoint drifts out slowly (second "
           "order, 1 + h^4/4), and symplectic Euler, which runs the circle as q'' = -q, keeps a "
           "closed orbit: its area factor is exactly 1, lap after lap.",
           {}};
  f.panels.push_back(
      {"circle-1-lap.png",
       "one lap, 16 steps per lap",
       {{{"converge", "--problem", "circle", "--integrators",
          "euler,backward-euler,midpoint,symplectic-euler", "--steps", "16", "--plot-paths",
          "circle-1-lap.png", "--panel-size", panel}}},
       ""});
  f.panels.push_back({"circle-10-laps.png",
                      "ten laps, 16 steps per lap: midpoint's slow drift, symplectic Euler's "
                      "closed orbit",
                      {{{"converge", "--problem", "circle", "--integrators",
                         "midpoint,symplectic-euler", "--steps", "16", "--laps", "10",
                         "--plot-paths", "circle-10-laps.png", "--panel-size", panel}}},
                      ""});
  return g.RunAndAdd(std::move(f));
}

// --- 2. gradient noise, interpolated, and its octaves ---------------------------

// `sample noise` of 2D noise over [0, 4]^2 (4 lattice cells a side).
Line NoiseLine(const Gallery& g, std::vector<std::string> flags, const std::string& file) {
  Line line{{"sample", "noise", "--dimension", "2"}, ""};
  line.args.insert(line.args.end(), flags.begin(), flags.end());
  for (const std::string& a :
       {std::string("--grid"), Grid(g.sizes().picture), std::string("--bounds"),
        std::string("0,0:4,4"), std::string("--out"), file}) {
    line.args.push_back(a);
  }
  return line;
}

absl::Status NoiseFigure(Gallery& g) {
  Figure f{"noise", "Perlin noise in 2D",
           "Random unit-slope gradients at the integer lattice points, then (left) each point "
           "takes the linear function g . (x - p) of its nearest lattice point p, and (right) "
           "the four corners' linear functions are blended with Perlin's 1985 smoothstep "
           "3u^2 - 2u^3 (--fade cubic; eddy's default is the quintic 2002 fade). Below: fBm, the "
           "sum of octaves at doubling frequency and halving amplitude (--gain 0.5), each octave "
           "alone (one-hot --band-weights) and their sum. Each picture is scaled to its own "
           "min..max, so the amplitudes x1, x1/2, ... are in the labels.",
           {}};
  f.panels.push_back({"noise-nearest.png",
                      "nearest-neighbour linear gradients",
                      {NoiseLine(g, {"--kind", "nearest"}, "noise-nearest.png")},
                      ""});
  f.panels.push_back({"noise-smoothstep.png",
                      "interpolated with smoothstep",
                      {NoiseLine(g, {"--octaves", "1", "--fade", "cubic"}, "noise-smoothstep.png")},
                      ""});
  const char* const kAmplitudes[] = {"x1", "x1/2", "x1/4", "x1/8", "x1/16"};
  for (int k = 0; k < 5; ++k) {
    const std::string file = absl::StrCat("fbm-octave-", k + 1, ".png");
    f.panels.push_back({file,
                        absl::StrCat("octave ", k + 1, " (f = ", 1 << k, "): ", kAmplitudes[k]),
                        {NoiseLine(g,
                                   {"--octaves", "5", "--fade", "cubic", "--band-weights",
                                    OneHot(k, 5)},
                                   file)},
                        ""});
  }
  f.panels.push_back({"fbm-sum.png",
                      "= fBm, 5 octaves",
                      {NoiseLine(g, {"--octaves", "5", "--fade", "cubic"}, "fbm-sum.png")},
                      ""});
  return g.RunAndAdd(std::move(f));
}

// --- 3. curl noise band by band --------------------------------------------------

constexpr int kBands = 5;

// The field flags of 2D curl noise of kBands octaves with `spectrum`, one
// band alone (band >= 0) or all.
std::vector<std::string> CurlBandFlags(const std::string& spectrum, int band) {
  std::vector<std::string> flags = {"--dimension", "2", "--octaves", absl::StrCat(kBands),
                                    "--spectrum", spectrum};
  if (band >= 0) flags.insert(flags.end(), {"--band-weights", OneHot(band, kBands)});
  return flags;
}

Line LicLine(const Gallery& g, std::vector<std::string> field, const std::string& bounds,
             const std::string& file) {
  Line line{{"lic"}, ""};
  line.args.insert(line.args.end(), field.begin(), field.end());
  for (const std::string& a : {std::string("--bounds"), bounds, std::string("--width"),
                               Px(g.sizes().picture), std::string("--height"),
                               Px(g.sizes().picture), std::string("--color-by-speed"),
                               std::string("--out"), file}) {
    line.args.push_back(a);
  }
  return line;
}

// One message of a command's --json output; DATA_LOSS naming `what`.
template <typename Message>
absl::StatusOr<Message> ParseOutput(absl::string_view json, absl::string_view what) {
  Message message;
  const auto parsed = google::protobuf::util::JsonStringToMessage(
      std::string(absl::StripAsciiWhitespace(json)), &message);
  if (!parsed.ok()) {
    return absl::DataLossError(absl::StrCat("gallery: ", what, ": ", parsed.ToString()));
  }
  return message;
}

// The RMS speed of a `sample velocity --json` answer.
absl::StatusOr<double> RmsOf(const std::string& json) {
  absl::StatusOr<v1::SampleVelocityResponse> response =
      ParseOutput<v1::SampleVelocityResponse>(json, "sample velocity --json");
  if (!response.ok()) return response.status();
  return RmsSpeed(*response);
}

absl::Status CurlFigure(Gallery& g) {
  Figure f{"curl", "Curl noise band by band",
           "2D curl noise v = (dpsi/dy, -dpsi/dx) of a 5-octave potential, one band at a time "
           "(one-hot --band-weights) and all together, as LIC pictures coloured by speed (each "
           "scaled to its own maximum). With --spectrum gain (potential amplitude x1/2 per "
           "octave) every velocity band is as fast as the first: the derivative doubles what "
           "the gain halves. With --spectrum kolmogorov the velocity band at frequency f "
           "falls as f^-5/6, Kolmogorov's law for turbulence. The RMS speed of each band (from "
           "`eddy sample velocity` on a 64x64 grid of the same square, the line under each "
           "picture) is in its label and in the plot.",
           {}};
  const std::string bounds = "0,0:4,4";
  render::Plot plot;
  plot.title = "RMS speed per band";
  plot.x_label = "log10 band frequency f";
  plot.y_label = "log10 RMS |v|";
  plot.reference_slopes = {-5.0 / 6.0, 0.0};
  plot.width = g.sizes().plot_width;
  plot.height = g.sizes().plot_height;
  std::vector<Line> sources;
  for (const std::string spectrum : {"gain", "kolmogorov"}) {
    render::PlotSeries series{spectrum, {}, {}, {}};
    for (int band = 0; band <= kBands; ++band) {
      const bool all = band == kBands;
      const std::vector<std::string> field = CurlBandFlags(spectrum, all ? -1 : band);
      const std::string file = all ? absl::StrCat("curl-", spectrum, "-all.png")
                                   : absl::StrCat("curl-", spectrum, "-band-", band + 1, ".png");
      Line sample{{"sample", "velocity"}, ""};
      sample.args.insert(sample.args.end(), field.begin(), field.end());
      sample.args.insert(sample.args.end(), {"--grid", "64x64", "--bounds", bounds, "--json"});
      Panel panel{file, "", {LicLine(g, field, bounds, file), sample}, ""};
      absl::StatusOr<std::string> json = g.RunPanel(panel);
      if (!json.ok()) return json.status();
      absl::StatusOr<double> rms = RmsOf(*json);
      if (!rms.ok()) return rms.status();
      panel.label = all ? absl::StrFormat("%s, all 5 bands: RMS |v| %.3f", spectrum, *rms)
                        : absl::StrFormat("%s, band %d (f = %d): RMS |v| %.3f", spectrum,
                                          band + 1, 1 << band, *rms);
      panel.note = "RMS |v| = sqrt(mean |v|^2) over the velocities sample velocity prints.";
      if (!all) {
        series.x.push_back(1 << band);
        series.y.push_back(*rms);
        sources.push_back(sample);
      }
      f.panels.push_back(std::move(panel));
    }
    plot.series.push_back(std::move(series));
  }
  if (absl::Status s = WritePlotFile(g.Path("curl-rms-per-band.png"), plot); !s.ok()) return s;
  f.panels.push_back({"curl-rms-per-band.png", "RMS speed per band: slope 0 against -5/6",
                      sources,
                      "Drawn by eddy gallery from the RMS of each band's sample velocity "
                      "(the lines above), log-log, with dashed reference slopes."});
  g.Add(std::move(f));
  return absl::OkStatus();
}

// --- 4. controlling the flow ------------------------------------------------------

absl::Status ControlFigure(Gallery& g) {
  Figure f{"control", "Controlling the flow",
           "Left: spatially varying band weights: inside --region 0,0,0,1 (a disk of radius 1 at "
           "the centre, blended over half its radius) every band is scaled by --region-gain 4, "
           "so the "
           "turbulence is stronger there; the gradients of the weights enter the curl by the "
           "product rule, so the flow stays divergence-free. Right: an obstacle: the potential "
           "is ramped to zero at the sphere's surface (Bridson et al. 2007), so the flow goes "
           "around it, with zero normal velocity at the boundary.",
           {}};
  const std::string bounds = "-2,-2:2,2";
  f.panels.push_back({"region.png",
                      "a region of stronger turbulence",
                      {LicLine(g,
                               {"--dimension", "2", "--octaves", "4", "--region", "0,0,0,1",
                                "--region-gain", "4"},
                               bounds, "region.png")},
                      ""});
  f.panels.push_back({"obstacle.png",
                      "an obstacle the flow goes around",
                      {LicLine(g,
                               {"--dimension", "2", "--octaves", "2", "--frequency", "0.5",
                                "--sphere", "0,0,0.8"},
                               bounds, "obstacle.png")},
                      ""});
  return g.RunAndAdd(std::move(f));
}

// --- 5. particles: noise vector field against curl noise ---------------------------

// The density CV of each Snapshot line of `watch --json`, against its time.
absl::Status ReadDensityCv(const std::string& json_lines, render::PlotSeries* series) {
  for (absl::string_view line : absl::StrSplit(json_lines, '\n', absl::SkipWhitespace())) {
    absl::StatusOr<v1::Snapshot> snapshot = ParseOutput<v1::Snapshot>(line, "watch --json");
    if (!snapshot.ok()) return snapshot.status();
    series->x.push_back(snapshot->time());
    series->y.push_back(snapshot->density_cv());
  }
  return absl::OkStatus();
}

absl::Status ParticlesFigure(Gallery& g) {
  Figure f{"particles", "Particles: a noise vector field against curl noise",
           "4000 particles start uniformly in a square and are advected (first order, "
           "x' = u(x), RK4) through a velocity field made of noise directly (--field noise: two "
           "decorrelated fBm channels, not divergence-free) or through curl noise of the same "
           "fBm. The trails show where they go: in the noise vector field they pile up in its "
           "sinks, which is why curl noise exists. The plot shows the clumping over time, the "
           "coefficient of variation of particle counts over a 64x64 grid of cells "
           "(Snapshot.density_cv): curl noise stays near the Poisson level of a uniform "
           "scatter (about 1 for 4000 particles in 4096 cells) while the noise vector field's "
           "grows. Particles that leave the square are re-emitted uniformly in it (--domain "
           "respawn); a periodic wrap would clump curl noise too, because the field is not "
           "periodic on the square, so what flows out of one side differs from what flows in "
           "at the other.",
           {}};
  render::Plot plot;
  plot.axes = render::PlotAxes::kLinear;
  plot.title = "clumping over time";
  plot.x_label = "t (s)";
  plot.y_label = "density CV";
  plot.width = g.sizes().plot_width;
  plot.height = g.sizes().plot_height;
  std::vector<Line> sources;
  for (const auto& [kind, name] : {std::pair<const char*, const char*>{"noise", "noise vector field"},
                                   {"curl", "curl noise"}}) {
    const std::string var = kind;
    // A lambda may not capture a structured binding in C++17 (clang says so).
    const std::string series_name = name;
    const std::string file = absl::StrCat("trails-", kind, ".png");
    const Line create{{"session", "create", "--field", kind, "--dimension", "2", "--octaves", "3",
                       "--particles", "4000", "--emitter", "box", "--emitter-half-extents",
                       "2,2,0", "--domain", "respawn", "--domain-box", "-2,-2:2,2", "--dt",
                       "0.005", "--integrator", "rk4", "--snapshot-every", "20", "--state", "running",
                       "--rate", "1000"},
                      var};
    const Line watch{{"watch", "$" + var, "--frames", "40", "--rate", "100", "--max-particles",
                      "1", "--json"},
                     ""};
    const Line render{{"render", "$" + var, "--frames", "40", "--rate", "100", "--width",
                       Px(g.sizes().picture), "--out", file},
                      ""};
    const Line remove{{"session", "delete", "$" + var}, ""};
    Panel panel{file, absl::StrCat("trails in the ", name), {create, watch, render, remove},
                "The trails of the frames render accumulates, after the frames watch shows."};
    if (absl::StatusOr<std::string> created = g.Run(create); !created.ok()) {
      return created.status();
    }
    // Once the session exists it is deleted, whatever fails in between.
    const absl::Status used = [&]() -> absl::Status {
      absl::StatusOr<std::string> watched = g.Run(watch);
      if (!watched.ok()) return watched.status();
      render::PlotSeries series{series_name, {}, {}, {}};
      if (absl::Status s = ReadDensityCv(*watched, &series); !s.ok()) return s;
      plot.series.push_back(std::move(series));
      return g.Run(render).status();
    }();
    const absl::Status removed = g.Run(remove).status();
    if (!used.ok()) return used;
    if (!removed.ok()) return removed;
    sources.push_back(create);
    sources.push_back(watch);
    f.panels.push_back(std::move(panel));
  }
  if (absl::Status s = WritePlotFile(g.Path("density-cv.png"), plot); !s.ok()) return s;
  f.panels.push_back({"density-cv.png", "density CV against time", sources,
                      "Drawn by eddy gallery from the density_cv and time of each Snapshot that "
                      "watch --json prints (the lines above; the sessions are deleted after)."});
  g.Add(std::move(f));
  return absl::OkStatus();
}

// --- index.html -----------------------------------------------------------------

std::string IndexHtml(const std::vector<Figure>& figures, int size) {
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
    << "<title>eddy gallery: ODEs and procedural turbulence</title>\n<style>\n"
    << "body{font-family:system-ui,sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;"
       "color:#222}\n"
    << ".panels{display:flex;flex-wrap:wrap;gap:1.2em}\n"
    << ".panel{flex:0 1 auto;max-width:100%}\n.panel img{max-width:100%;border:1px solid #ddd}\n"
    << "pre.command{background:#f4f4f4;padding:.5em;white-space:pre-wrap;word-break:break-all;"
       "font-size:12px;max-width:"
    << std::max(480, 2 * size) << "px}\n.note{color:#555;font-size:13px}\n</style>\n</head>\n<body>\n"
    << "<h1>eddy gallery: ODEs and procedural turbulence</h1>\n"
    << "<p>The figures of the lecture eddy grew out of (CS5643, Steve Marschner, "
       "&ldquo;ODEs and procedural turbulence&rdquo;), made by <code>eddy gallery --out DIR "
       "--size "
    << size
    << "</code> against a running eddyd. Each picture was written by the eddy command line "
       "shown under it, run in DIR; to make one again, run its lines there (with "
       "<code>--server HOST:PORT</code> or <code>$EDDY_SERVER</code> naming the server).</p>\n";
  h << "<ol>\n";
  for (const Figure& f : figures) {
    h << "<li><a href=\"#" << f.anchor << "\">" << XmlEscape(f.title) << "</a></li>\n";
  }
  h << "</ol>\n";
  for (const Figure& f : figures) {
    h << "<section id=\"" << f.anchor << "\">\n<h2>" << XmlEscape(f.title) << "</h2>\n<p>"
      << XmlEscape(f.caption) << "</p>\n<div class=\"panels\">\n";
    for (const Panel& p : f.panels) {
      h << "<figure class=\"panel\">\n<img src=\"" << XmlEscape(p.file) << "\" alt=\""
        << XmlEscape(p.label) << "\">\n<figcaption>" << XmlEscape(p.label) << "</figcaption>\n";
      h << "<pre class=\"command\">";
      for (const Line& line : p.lines) h << XmlEscape(ShellLine(line)) << "\n";
      h << "</pre>\n";
      if (!p.note.empty()) h << "<p class=\"note\">" << XmlEscape(p.note) << "</p>\n";
      h << "</figure>\n";
    }
    h << "</div>\n</section>\n";
  }
  h << "</body>\n</html>\n";
  return h.str();
}

}  // namespace

int RunGallery(CommandContext& ctx, const Args& args) {
  std::string out_dir;
  int32_t size = 256;
  FlagSet flags("eddy gallery --out DIR [flags]",
                "Makes the figures of the lecture eddy grew out of (ODEs and procedural\n"
                "turbulence) with real calls to eddyd: the integrators' orbits on the circle,\n"
                "gradient noise and fBm, curl noise band by band, region and obstacle flows,\n"
                "and particles in a noise vector field against curl noise. Writes the PNGs\n"
                "and DIR/index.html, which shows each picture with the eddy command lines\n"
                "that made it (each run in-process through the same dispatcher).");
  flags.AddString("out", &out_dir, "directory for the PNGs and index.html (created)", "DIR");
  flags.AddInt("size", &size, "edge of the square pictures, pixels, [64, 1024]", "PX");
  if (int code = ctx.ParseFlagsOnly(flags, args); code >= 0) return code;
  if (out_dir.empty()) return ctx.UsageError(flags, "--out DIR is required");
  if (size < 64 || size > 1024) {
    return ctx.UsageError(flags, absl::StrCat("--size must be in [64, 1024], got ", size));
  }
  std::error_code error;
  std::filesystem::create_directories(out_dir, error);
  if (error) return ctx.Failure(absl::StrCat("cannot create ", out_dir, ": ", error.message()));

  Gallery gallery(ctx, out_dir, SizesFor(size));
  for (auto* figure : {IntegratorsFigure, NoiseFigure, CurlFigure, ControlFigure, ParticlesFigure}) {
    if (absl::Status s = figure(gallery); !s.ok()) {
      if (!absl::IsInternal(s)) return ctx.Failure(s);
      // A command line failed: its own message and exit code.
      ctx.ClearStatus();
      ctx.err() << "eddy " << s.message();
      return gallery.last_code();
    }
    ctx.Status(absl::StrFormat("gallery: %d figures", gallery.figures().size()));
  }
  ctx.ClearStatus();
  const std::string index = gallery.Path("index.html");
  if (absl::Status s = WriteTextFile(index, IndexHtml(gallery.figures(), size)); !s.ok()) {
    return ctx.Failure(s);
  }
  size_t pictures = 0;
  for (const Figure& f : gallery.figures()) pictures += f.panels.size();
  ctx.out() << absl::StrFormat("wrote %s (%d figures, %d pictures)\n", index,
                               gallery.figures().size(), pictures);
  return kExitOk;
}

}  // namespace eddy::cli
