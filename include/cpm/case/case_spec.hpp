/// \file case_spec.hpp
/// \brief The validated, immutable description of one simulation case (plain data, no PETSc objects).
///
/// The loader (case_loader.hpp) fills it from YAML with every default applied; everything below
/// the loader reads only this struct. SI units throughout: m, s, kg, Pa.
#pragma once

#include <array>
#include <string>
#include <vector>

namespace cpm::casefile {

using Point = std::array<double, 2>;

/// A wall polyline. Wall particles lie on it; dummy layers are offset to the side away from the
/// fluid. `fluid_side` says on which side of the direction of travel the fluid lies.
struct WallSpec {
  std::string name;
  std::vector<Point> points; ///< at least 2, consecutive points distinct
  enum class Side { left, right } fluid_side = Side::left;
  int body = 0; ///< 0: fixed; 1: the wave paddle (moved rigidly by the wave maker)
};

/// A named part of the boundary that probes refer to (force integration, face sensors).
struct FaceSpec {
  std::string name;
  std::vector<Point> points;
};

/// A region filled with fluid particles on the lattice at t = 0 (box or polygon).
struct FluidRegionSpec {
  enum class Shape { box, polygon } shape = Shape::box;
  Point lo{0, 0}, hi{0, 0};  ///< box corners (shape == box)
  std::vector<Point> polygon; ///< closed implicitly (shape == polygon)
  /// Optional standing-wave perturbation of the top surface: y_top(x) = lo.y.. + amplitude cos(pi mode (x - x0)/L)
  double wave_amplitude = 0.0; ///< 0: flat top
  int wave_mode = 1;
  /// Lattice origin: points (ox + i l0, oy + j l0). The flume puts a row exactly at the still
  /// level. Not a YAML key (geometry regions always use the origin).
  Point lattice_origin{0, 0};
  /// Top surface given as a polyline (the direct solitary wave), used with shape polygon.
  bool from_flume = false;
};

struct GeometrySpec {
  std::vector<WallSpec> walls;
  std::vector<FluidRegionSpec> fluid;
  Point domain_lo{0, 0}, domain_hi{0, 0}; ///< particles leaving this box are removed and counted
  bool domain_given = false;              ///< false: bounding box of walls + fluid, grown by 4 l0
  std::vector<FaceSpec> faces;            ///< from the flume: seaward, crest, lee (empty otherwise)
};

/// Seawall on the flume bed (flume.md): a parametric section (toe, seaward face, crest, lee face,
/// heel) or an explicit polyline from toe to heel.
struct SeawallSpec {
  enum class Type { none, section, polyline } type = Type::none;
  double slope = 0.076 / 0.3;  ///< seaward face rise/run (S1 = 0.25 ... S4 = 2); ignored if vertical
  bool vertical = false;       ///< S5
  Point crest{10.9, 0.256};    ///< seaward crest edge P3
  double crest_width = 0.048;  ///< P3 to P4
  double lee_run = 1.8;        ///< lee face 1:lee_run (run per unit rise), from P4 down to the bed
  enum class Toe { bed, level } toe = Toe::bed; ///< bed: the toe slides along the bed; level: toe at z = toe_level
  double toe_level = 0.18;
  std::vector<Point> points;   ///< polyline: toe ... heel, both on the bed
};

/// A wave flume (flume.md): a bed polyline from the paddle (or start wall) to the end wall, an
/// optional seawall, vertical walls at both ends, still water at z = depth seaward of the first
/// point where the bed rises above it.
struct FlumeSpec {
  bool enabled = false;
  std::vector<Point> bed;     ///< x strictly increasing; bed[0].x is the paddle rest position
  double wall_height = 0.6;   ///< top of the paddle and of the end wall
  double depth = 0.0;         ///< water.depth: still-water level h0 (z above the floor)
  SeawallSpec seawall;
  /// Expanded bed with the seawall spliced in (x non-decreasing), filled by the loader.
  std::vector<Point> profile;
};

/// The incident wave: a Goring paddle, or a solitary wave placed directly (method.md section 8).
struct WaveSpec {
  enum class Type { none, paddle, solitary } type = Type::none;
  double height = 0.0;       ///< target H
  double input_height = 0.0; ///< H the paddle is driven with (0: = height; calibration changes it)
  double crest_x = 0.0;      ///< solitary: initial crest position
  double time_origin_x = 0;  ///< lab clock t_lab = 0 when the theoretical crest passes this x
  bool has_time_origin = false;
  struct Calibration {
    bool enabled = false;
    std::string gauge;        ///< name of a gauge probe
    double tolerance = 0.01;  ///< relative crest error accepted
    int max_iterations = 4;
  } calibration;
};

struct FluidSpec {
  double density = 1000.0;
  double viscosity = 1.0e-6; ///< kinematic, m^2/s
  Point gravity{0.0, -9.81};
};

struct ResolutionSpec {
  double l0 = 0.01;
  double jitter = 0.0; ///< initial fluid positions perturbed by up to +-jitter l0 (testing the method's robustness)
  int seed = 1;        ///< of the jitter; the same seed gives the same particles on any rank count
};

struct TimeSpec {
  double end = 1.0;
  enum class Mode { fixed, adaptive } mode = Mode::adaptive;
  double dt = 5.0e-4;    ///< fixed mode: the step; adaptive mode: the largest step allowed
  double cfl = 0.2;      ///< adaptive target Courant number v_max dt / l0
  double cfl_max = 0.25; ///< bound that fixed dt must respect (method.md section 2)
  enum class CflBreach { warn, stop } on_cfl_breach = CflBreach::warn;
};

struct ShiftingSpec {
  bool enabled = true;
  /// How far a particle is shifted: per step (dr = -A h^2 grad C, Lind et al. 2012), or scaled by
  /// its own speed (dr = -A h |v| dt grad C, Skillen et al. 2013), which vanishes in still water.
  enum class Scaling { step, velocity } scaling = Scaling::step;
  double coefficient = 0.05;   ///< A (dimensionless; 0.05 suits step scaling, 1-4 velocity scaling, measured in docs/stability.md)
  double max_fraction = 0.05;  ///< |dr| clamp, fraction of l0, per step
  bool surface_tangential = true;
};

/// Packing of the fill before t = 0 (geometry/fill_packing.hpp): the lattice cut by a sloping wall
/// is not a rest state of shifting and the density term, so still water next to a slope moves.
struct PackingSpec {
  int iterations = 0;       ///< shifting-only iterations at most; 0: the fill as generated
  double tolerance = 1e-5;  ///< stop once every shift below the surface region is below this x l0
  bool volumes = true;      ///< then fit each fluid particle's volume so that n = n0 exactly
};

struct CollisionSpec {
  bool enabled = true;
  double distance_ratio = 0.8; ///< pairs closer than this x l0 collide
  double restitution = 0.2;
  /// With numerics.regularisation_dt > 0, each impulse is multiplied by min(1, dt / regularisation_dt):
  /// the same pairs collide every step, so a per-step impulse would double its dissipation per
  /// second each time dt halves (docs/accuracy-vs-cost.md 2.2). Capped at 1: a longer step than the
  /// reference never reverses an approach by more than (1 + e).
  bool per_second = true;
};

struct NumericsSpec {
  enum class Weight { mps, quartic } weight = Weight::mps;
  double support_ratio = 3.1;   ///< r_d / l0 for the WLS operators
  double density_ratio = 2.1;   ///< r_e / l0 for the number-density sum
  double arc_radius_ratio = 1.0; ///< R / l0 for the arc method
  double wet_sector_shrink_deg = 15.0;
  enum class Source { divergence, density, mixed } source = Source::mixed;
  double density_weight = 0.01; ///< mixed source: weight of the density-error term
  double artificial_viscosity = 0.0; ///< added to the kinematic viscosity, m^2/s
  /// per-step hyperviscous damping of particle-scale velocity noise: u -= C l0^4 L(L(u)) each step
  /// with the CPM Laplacian L (docs/seawall.md section 7); dimensionless, 0: off
  double hyperviscosity = 0.0;
  /// The step at which the per-step regularisations are given (s); 0: per step at any dt. Above
  /// 0, the density weight, the hyperviscosity and shifting's cap (and its displacement with step
  /// scaling; velocity scaling has dt in it already) scale with
  /// dt / regularisation_dt every step, and so does the collision impulse (capped, see
  /// CollisionSpec::per_second), so that they act the same per second of flow at any dt
  /// (a time-step study then measures the time integration, not the regularisation).
  double regularisation_dt = 0.0;
  bool dry_wall_surface = true;      ///< fluid touching a dry wall particle counts as free surface
  int min_neighbors = 6;
  double rcond_min = 1.0e-6; ///< below: the 2nd-order stencil is rejected (fallback counted)
  /// Largest fraction of the fluid that may sit off the free surface without a 2nd-order stencil
  /// (those rows get p = 0) in one step; more stops the run: the operators no longer hold there.
  double stencil_fallback_limit = 0.01;
  ShiftingSpec shifting;
  PackingSpec packing;
  CollisionSpec collision;
  enum class Penetration { stop, reflect } on_penetration = Penetration::stop;
  /// A fluid particle outside geometry.domain: removed and counted (flumes spill off their end),
  /// or a fault that stops the run (closed tanks, where it means a leak).
  enum class Escape { remove, stop } on_escape = Escape::remove;
  /// PPE row of a wet wall particle: the CPM Laplacian (the paper), or extrapolation from the
  /// fluid with the hydrostatic Neumann term (Adami et al. 2012 style).
  enum class WallRow { laplacian, extrapolation } wall_row = WallRow::extrapolation;
  /// Wet test of wall particles: the arc test on the inward half circle (method.md section 9), or
  /// proximity (at least wall_min_fluid fluid particles within 2R in front of the wall).
  enum class WallWet { arc, proximity } wall_wet = WallWet::proximity;
  /// Pressure gradient of free-surface particles: the 2nd-order fit (one-sided extrapolation) or a first-order fit.
  enum class SurfaceGradient { second, first } surface_gradient = SurfaceGradient::first;
  /// Kernel of the number-density sum: the MPS weight r_e/r - 1 within r_e (the paper's reading), or
  /// the Wendland C2 kernel with support r_d (smooth: close pairs do not dominate the sum).
  enum class DensityKernel { mps, wendland } density_kernel = DensityKernel::wendland;
  bool clamp_negative_pressure = true; ///< p = max(p, 0) after the solve (tensile-instability guard)
  int wall_min_fluid = 2;              ///< a wall particle needs this many fluid neighbours within 2 l0 to be wet
  /// A fluid particle the arcs leave interior whose number density is below this fraction of n0
  /// is made free surface (p = 0): a loose cloud (an overtopped film, splash) whose arcs happen to
  /// close cannot carry an incompressible PPE row (docs/seawall.md section 7). 0: off.
  double sparse_surface_density = 0.7;
  /// Free-surface pressure: 0 is the paper's p = 0 at the surface particle's centre; D > 0 gives
  /// each free-surface fluid particle the PPE row p + d n . grad p = 0, the pressure extrapolated
  /// to zero at d = D l0 beyond it along its outward normal (docs/validation.md sections 2 and 4).
  double surface_distance_ratio = 0;
};

struct ProbeSpec {
  enum class Type { front, column_height, pressure, kinetic_energy, volume, gauge, force, overtopping, runup, surface_mode } type = Type::volume;
  std::string name;
  Point point{0, 0};   ///< pressure: sample point (resolved from face + x/fraction if those are given)
  std::string face;    ///< pressure (on a face), force: a geometry face name
  double fraction = -1; ///< pressure on a face: position along it by length, 0..1 (-1: use x)
  double level = 0;    ///< still-water level for eta and run-up (flume depth)
  bool has_level = false;
  std::vector<Point> points; ///< force: the face polyline (resolved from face)
  double x_min = 0, x_max = 0; ///< runup: the shoreline search range; surface_mode: the tank's length
  int mode = 1;                ///< surface_mode: n of cos(n pi (x - x_min) / (x_max - x_min)), 1 .. max_mode
  static constexpr int max_mode = 50;
  double x = 0.0;      ///< column_height, gauge: strip centre; overtopping: crest line; pressure on a face
  double width = 0.0;  ///< column_height: strip width (0: 2 l0)
  enum class Direction { plus_x, minus_x } direction = Direction::plus_x; ///< front: which way
  double origin = 0.0; ///< front: reported as position - origin
};

/// Dynamic slab rebalancing: every `interval` steps the weighted particle count of each slab is
/// compared with the mean, and the cuts are recomputed when the largest exceeds it by `threshold`.
/// Counts, not timings, decide, so a run and its restart make the same decisions.
struct BalanceSpec {
  int interval = 50;       ///< steps between checks; 0: the slabs stay as first cut
  double threshold = 1.05; ///< re-cut when max / mean of the slab weights exceeds this
};

struct OutputSpec {
  std::string dir = "out";
  double snapshot_interval = 0.0;   ///< 0: only the first and last states
  double timeseries_interval = 0.0; ///< 0: every step
  int monitor_every = 10;           ///< progress line every N steps (0: never)
  /// Snapshot datasets besides position (always written); see io/snapshot_writer.hpp.
  std::vector<std::string> fields = {"velocity", "pressure", "density", "volume", "kind", "gid", "free_surface", "owner_rank"};
  int compression = 0;                  ///< gzip level of snapshot datasets, 0 (none) .. 9
  double checkpoint_interval = 0.0;     ///< simulated seconds between checkpoints (0: none periodic)
  double checkpoint_wall_interval = 900.0; ///< wall-clock seconds between checkpoints (0: none periodic)
};
/// Snapshot fields a case may ask for.
inline const std::vector<std::string> &snapshot_field_names()
{
  static const std::vector<std::string> names = {"velocity", "pressure", "density", "volume", "kind", "gid", "free_surface", "owner_rank"};
  return names;
}

struct CaseSpec {
  std::string source_file;
  std::string name;
  std::string description;
  FluidSpec fluid;
  GeometrySpec geometry;
  FlumeSpec flume;
  WaveSpec wave;
  ResolutionSpec resolution;
  TimeSpec time;
  NumericsSpec numerics;
  BalanceSpec balance;
  std::vector<ProbeSpec> probes;
  OutputSpec output;
  /// The `petsc:` block flattened to "-key value" pairs (nesting joined by '_').
  std::vector<std::pair<std::string, std::string>> petsc_options;
};

} // namespace cpm::casefile
