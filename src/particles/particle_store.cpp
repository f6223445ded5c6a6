/// \file particle_store.cpp
/// \brief SoA storage operations: resize, pack/unpack of persistent records, permutation, compaction.
#include <cpm/core/buffers.hpp>
#include <cpm/particles/particle_store.hpp>
#include <cstring>
#include <type_traits>

namespace cpm::particles {

void ParticleStore::resize(std::size_t n)
{
  for (auto *f : {&x, &y, &u, &v, &p, &nx, &ny, &vol}) f->resize(n);
  gid.resize(n);
  link.resize(n);
  body.resize(n);
  kind.resize(n);
  free_surface.resize(n);
  row.resize(n);
}

ParticleRecord ParticleStore::record(std::size_t i) const
{
  return ParticleRecord{x[i], y[i], u[i], v[i], p[i], nx[i], ny[i], gid[i], link[i], body[i], kind[i], vol[i]};
}

void ParticleStore::set_record(std::size_t i, const ParticleRecord &r)
{
  x[i] = r.x, y[i] = r.y, u[i] = r.u, v[i] = r.v, p[i] = r.p, nx[i] = r.nx, ny[i] = r.ny;
  gid[i] = r.gid, link[i] = r.link, body[i] = r.body, kind[i] = r.kind, vol[i] = r.vol;
  free_surface[i] = 0;
  row[i] = -1;
}

void ParticleStore::push_back(const ParticleRecord &r)
{
  resize(n_owned + 1);
  set_record(n_owned, r);
  ++n_owned;
}

namespace {
/// a[k] = a[perm[k]] for k < n, through scratch (8 bytes per particle, whatever the field)
template <class T> void gather(std::vector<T> &a, const std::vector<std::size_t> &perm, std::size_t n, std::vector<std::uint64_t> &scratch)
{
  static_assert(sizeof(T) <= sizeof(std::uint64_t) && std::is_trivially_copyable_v<T>);
  unsigned char *buf = reinterpret_cast<unsigned char *>(scratch.data());
  for (std::size_t k = 0; k < n; ++k) std::memcpy(buf + k * sizeof(T), &a[perm[k]], sizeof(T));
  std::memcpy(a.data(), buf, n * sizeof(T));
}
} // namespace

void ParticleStore::permute_owned(const std::vector<std::size_t> &perm)
{
  // field by field through one 8-byte scratch, not whole records (80 bytes a particle kept
  // between steps)
  m_scratch.resize(n_owned);
  n_ghost = 0;
  resize(n_owned);
  for (auto *f : {&x, &y, &u, &v, &p, &nx, &ny, &vol}) gather(*f, perm, n_owned, m_scratch);
  gather(gid, perm, n_owned, m_scratch), gather(link, perm, n_owned, m_scratch);
  gather(body, perm, n_owned, m_scratch), gather(kind, perm, n_owned, m_scratch);
  release(m_scratch); // not held through the step (include/cpm/core/buffers.hpp)
}

void ParticleStore::compact_owned(const std::vector<std::uint8_t> &keep)
{
  std::size_t k = 0;
  for (std::size_t i = 0; i < n_owned; ++i)
    if (keep[i]) {
      if (k != i) set_record(k, record(i));
      ++k;
    }
  n_owned = k;
  n_ghost = 0;
  resize(n_owned);
}

void ParticleStore::copy_owned_from(const ParticleStore &o)
{
  const std::size_t n = o.n_owned;
  auto take = [n](auto &dst, const auto &src) { dst.assign(src.begin(), src.begin() + n); };
  take(x, o.x), take(y, o.y), take(u, o.u), take(v, o.v), take(p, o.p), take(nx, o.nx), take(ny, o.ny);
  take(gid, o.gid), take(link, o.link), take(body, o.body), take(kind, o.kind), take(vol, o.vol);
  take(free_surface, o.free_surface), take(row, o.row);
  n_owned = n, n_ghost = 0;
}

} // namespace cpm::particles
