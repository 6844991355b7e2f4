// lensmap compare — the report of a comparison: JSON, CSV, the SVG plot and the table.
//
// Pure text formatting (no I/O); `lensmap compare` writes the texts with the images, as one
// io::OutputTransaction.
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "builder/prepare.h"

#include "core/expected.h"

namespace lensmap::compare {

// One model's figures over one part of the image (RunOptions::parts), as the series fields.
struct PartRow {
  std::string name;
  long long pixels = 0;  // the part's glass pixels
  double angle_mean_deg = 0, angle_p95_deg = 0, psnr_db = 0;
};

// One model's figures over a group of pixels told from the reference's paths (Report::groups),
// as the mirror and series fields.
struct GroupRow {
  double rmse = 0, psnr_db = 0, mae = 0;
  double angle_mean_deg = 0, angle_p95_deg = 0;  // where the model and the reference refracted
};

// The groups of pixels told from what the reference's paths met
// (reference::RaytraceStats::specular_events, glass_objects), measured apart with probes.
enum class PixelGroup {
  second_specular,     // a second specular event: another glass or mirror object, or the same again
  glass_behind_glass,  // a path crossed two distinct glass objects
};
inline constexpr int kPixelGroupCount = 2;
// "second_specular", "glass_behind_glass": the JSON / CSV fields' prefix.
const char* ToString(PixelGroup g);

// One model's row. Field names are the JSON / CSV column names.
struct ModelRow {
  std::string model;
  // The render looked glass and mirrors up in their near-field probes. Written (JSON, CSV) only
  // in a report with probes (Report::near_field), as are the mirror and probe fields below.
  bool near_field = false;
  double seconds_median = 0, seconds_min = 0, seconds_max = 0;  // render::Render only
  double speedup_vs_reference = 0;        // reference seconds / seconds_median
  double cost_vs_mirror = 0;              // seconds_median / the mirror-material render's median
  double rmse = 0, psnr_db = 0, mae = 0;  // linear RGB over the reference's glass pixels
  // The same over the mirror pixels (Report::mirror_pixels); with probes only.
  double mirror_rmse = 0, mirror_psnr_db = 0, mirror_mae = 0;
  double angle_mean_deg = 0, angle_p95_deg = 0, angle_max_deg = 0;
  long long angle_pixels = 0;  // pixels where both directions exist
  // The same over the model's own domain: the pixels none of whose glass samples fell back
  // (the rims and grazing entries where a lens does not exist are left out; `none` never
  // falls back). What the model gets wrong where it applies, next to the whole picture.
  double domain_angle_mean_deg = 0, domain_angle_p95_deg = 0;
  long long domain_pixels = 0;
  long long nan_count = 0;  // non-finite values in the model's image (must be 0)
  long long glass_samples = 0;
  // The same as rmse, psnr_db and the angles over the series pixels (Report::series_pixels);
  // written only in a report that has them.
  double series_psnr_db = 0, series_angle_mean_deg = 0, series_angle_p95_deg = 0;
  // Per PixelGroup: the figures over its pixels; written only in a report with probes for the
  // groups that have pixels (Report::groups).
  GroupRow groups[kPixelGroupCount];
  std::vector<PartRow> parts;  // per part, in Report::parts order; written only with parts
  // Near-field lookups of the first run (render::RenderStats); with probes only.
  long long probe_lookups = 0, probe_hits = 0, probe_unconverged = 0;
  std::vector<std::pair<std::string, long long>> fallbacks;   // every Fallback name -> count
  std::vector<std::pair<std::string, long long>> lens_paths;  // every LensPath name -> count
};

// How a row is named in the table and the plot, and its images' file stem: the model, with
// "+nf" (table, plot) or "_nf" (files) for a near-field row.
std::string RowLabel(const ModelRow& row);
std::string RowFileStem(const ModelRow& row);

// One baked probe.
struct ProbeRow {
  std::string object;
  int face_size = 0;
  double center[3] = {0, 0, 0};
};

struct Report {
  std::string scene;  // the scene file as given
  int width = 0, height = 0, spp = 0, runs = 0, threads = 0;
  // The reference.
  std::string reference_model = "raytrace";
  double reference_seconds = 0;        // tracing and shading (RaytraceStats::seconds)
  double reference_build_seconds = 0;  // the Embree BVH build, not in reference_seconds
  double reference_mray_per_s = 0;     // rays traced / reference_seconds / 1e6
  long long reference_rays = 0;
  // Its depth (interfaces per path) and the paths it stopped there, unfinished (light trapped
  // by total internal reflection: those pixels' reference is the trapped ray's direction).
  int reference_max_depth = 16;
  long long reference_depth_exceeded = 0;
  long long glass_pixels = 0;  // pixels where the reference's exit direction is non-zero
  double peak = 0;             // the PSNR peak: largest reference linear RGB value there
  double mirror_seconds = 0;   // median of the mirror-material renders
  // NiceCeil of the largest p95 angle of the models other than `none`: the widest of their heat
  // maps' scales (each heat map has its own, HeatmapScale).
  double heatmap_scale_deg = 0;
  // The parts of the image reported apart (RunOptions::parts): name and glass pixels each; the
  // rest of the glass pixels are in no part. None: no part fields are written.
  std::vector<std::pair<std::string, long long>> parts;
  // The near field: whether the scene has probes (then every model has two rows, off then on),
  // the probes, the bake's time (apart from every render's) and the model of glass seen in
  // them; the mirror pixels (the reference's nearest object is a mirror) and their PSNR peak.
  // Pixels whose every glass sample crossed four or more glass surfaces (a wine glass's
  // walls, a glass of water, two balls in a row: the series of lenses), from the models' lens
  // AOV; 0: none, and the series fields are not written.
  long long series_pixels = 0;
  bool near_field = false;
  std::vector<ProbeRow> probes;
  double bake_seconds = 0;
  std::string bake_model;
  long long mirror_pixels = 0;
  double mirror_peak = 0;
  // Per PixelGroup, with probes: its pixels and the reference's largest value there (the PSNR
  // peak); a group without pixels is not written.
  struct Group {
    long long pixels = 0;
    double peak = 0;
  };
  Group groups[kPixelGroupCount];
  bool HasGroup(PixelGroup g) const { return near_field && groups[int(g)].pixels > 0; }
  // The glass objects whose lattice of lenses was fitted (or read from the fit cache), as the
  // preparation recorded them (builder::PrepareOptions::measure_curvature: the error against the
  // sphere or ellipsoid the world-space mesh is, when it is one).
  std::vector<builder::ObjectCurvature> curvature;
  std::vector<ModelRow> models;
};

// report.json: {"scene", "width", "height", "spp", "runs", "threads",
// "reference": {"model", "seconds", "build_seconds", "mray_per_s", "rays", "max_depth",
// "depth_exceeded"}, "glass_pixels",
// "psnr_peak", "mirror_seconds", "heatmap_scale_deg", ["curvature": [{"object", "estimator",
// "cached", "from_normals", "from_positions", "bad_normals", "reference": null or {"kind",
// "median_H", "max_H"}}] when some object's curvature was fitted], "models": [rows]}; a row's
// fields in the
// order of ModelRow (angle_pixels and glass_samples included), "fallbacks" and "lens_paths"
// objects. A PSNR of
// +infinity (identical images) is written as null. With probes (near_field) also, after
// "glass_pixels": "mirror_pixels", "mirror_psnr_peak", "near_field": {"probes": [{"object",
// "face_size", "probe": [x, y, z]}], "bake_seconds", "bake_model"} (after "mirror_psnr_peak",
// per group with pixels (Report::HasGroup): "<group>_pixels", "<group>_psnr_peak"); and in every
// row
// "near_field" (a boolean, after "model"), "mirror_rmse", "mirror_psnr_db", "mirror_mae" (after
// "mae"), "probe_lookups", "probe_hits", "probe_unconverged" (before "fallbacks"). Without
// probes the report is as it has always been. Per group with pixels, in every row after the
// series fields: "<group>_rmse", "<group>_psnr_db", "<group>_mae", "<group>_angle_mean_deg",
// "<group>_angle_p95_deg". With parts also "parts": [{"name", "pixels"}]
// after "glass_pixels" (and "series_pixels"), and in every row "parts": [{"name", "pixels",
// "angle_mean_deg", "angle_p95_deg", "psnr_db"}] before "nan_count". Indented by 2, ending in
// a newline.
std::string ReportJson(const Report& report);

// report.csv: a header line, then one line per row; fallbacks and lens_paths as
// "name=count;..." (non-zero counts only). With probes, the columns of ReportJson's rows in its
// order (near_field as true / false); with parts, per part "part_<name>_pixels",
// "part_<name>_angle_mean_deg", "part_<name>_angle_p95_deg", "part_<name>_psnr_db" where the JSON
// has "parts"; the groups' row fields where the JSON has them.
std::string ReportCsv(const Report& report);

// plot.svg: angle_mean_deg (log) against seconds_median (log), one labelled <circle> per
// model (filled on the Pareto front, hollow when another model is both faster and more
// accurate), the Pareto front as one <polyline>, the reference's time as a vertical line, decade
// (and 2, 5) tick labels on both axes, and a legend (class "legend") right of the frame saying
// what filled and hollow points and the line mean. Errors below 1e-4 degrees are drawn at 1e-4.
std::string PlotSvg(const Report& report);

// The angle (degrees) at the top of a model's heat-map colour ramp: its p95 angle rounded up
// (NiceCeil), at least 1e-4, so that each map spans its own errors whatever the other models'
// (paraxial's one-degree errors next to a plate's twenty); the 5% above it saturate.
double HeatmapScale(const ModelRow& row);

// A box in plot.svg's user units (y down): left, top, width, height.
struct PlotBox {
  double x = 0, y = 0, width = 0, height = 0;
};

// Whether the boxes share interior area (boxes that only touch do not).
bool BoxesIntersect(const PlotBox& a, const PlotBox& b);

// One model's label in plot.svg: its text, drawn left-aligned in `box` (the text's extent in
// the SVG's 12-unit sans-serif font, estimated from above), and the model's point.
struct PlotLabel {
  int model = 0;  // index into Report::models
  std::string text;
  PlotBox box;
  double point_x = 0, point_y = 0;
  bool leader = false;  // the box is away from the point: a line joins them
};

// The labels of plot.svg, one per model drawn (a model without a finite time has no point),
// placed greedily from the top point down: beside the point (right and up, right and down,
// then left), else farther up or down on either side with a leader line. No two boxes
// intersect, nor a box and any point's marker, the reference's label or the legend, and a box keeps
// clear of other points (so it reads as its own point's); boxes stay inside the plot frame when
// there is room.
std::vector<PlotLabel> PlotLabels(const Report& report);

// The table for a person (stderr): model (RowLabel), median s, speedup, cost vs mirror, RMSE,
// PSNR, mean/p95/max angle, fallbacks (non-zero ones); with probes also the mirror pixels' PSNR
// and a line on the bake; a line on the series pixels, one per group with pixels, and one per
// part.
std::string FormatTable(const Report& report);

// A number rounded up to 1, 2 or 5 times a power of ten (0 stays 0).
double NiceCeil(double x);

}  // namespace lensmap::compare
