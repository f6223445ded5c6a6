/// \file flume_geometry.hpp
/// \brief Expansion of a flume description (bed, seawall, still water, wave) into the plain
/// geometry every other module reads: wall polylines, the fluid region, named faces and the domain.
///
/// The seawall section follows flume.md: the crest edges P3 and P4 and the lee face 1:lee_run
/// stay fixed, and the toe P2 moves with the seaward slope (along the bed, or at a fixed level).
/// Pure functions, no PETSc or MPI; called by the case loader, so a flume case is validated and
/// resolved like any other. Not collective.
#pragma once
#include <cpm/case/case_spec.hpp>
#include <string>
#include <vector>

namespace cpm::casefile {

/// Height of a polyline with non-decreasing x at x (clamped to its ends; at a vertical step, the top).
double profile_height(const std::vector<Point> &profile, double x);

/// The bed with the seawall spliced in, and the faces seaward / crest / lee. False with a message
/// if the section does not fit the bed (e.g. the lee face never meets it).
bool seawall_profile(const FlumeSpec &f, std::vector<Point> *profile, std::vector<FaceSpec> *faces, std::string *why);

/// First x >= x_from where the profile reaches the surface z = surface(x) (the still-water
/// shoreline when surface is flat); the flume end if it never does.
double shoreline_x(const std::vector<Point> &profile, double level, double x_from);

/// The direct solitary start's fill keeps the lattice rows (at h0 + k l0) up to h0 + this cut, so
/// the top of each column is the row nearest h0 + eta: rows only below h0 + eta held 60-66% of the
/// bulge at l0 = 0.02 (88% at 0.005).
double direct_fill_cut(double eta, double l0);

/// Height above h0 of a direct start's top lattice row where the wave stands eta above h0; the
/// initial pressure is hydrostatic below it.
double direct_fill_rise(double eta, double l0);

/// Fill s.geometry (walls, fluid region, faces, domain) from s.flume and s.wave at resolution
/// s.resolution.l0. False with a message if the flume leaves no water or the wave does not fit.
bool expand_flume(CaseSpec &s, std::string *why);

/// The most fluid particles a case may have: PETSc here indexes with 32-bit integers, so the PPE
/// cannot have more rows. The loader and the flume expansion refuse beyond it.
constexpr double kMaxFluidParticles = 2147483647.0;

} // namespace cpm::casefile
