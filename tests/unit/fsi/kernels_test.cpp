// Element kernels of pulmo-fsi (solver/fsi/kernels): Q1 shape functions, the element map
// on the unit reference cube, the metric tensor, the mass matrix, tau_M.
#include <gtest/gtest.h>

#include <cmath>

#include "solver/fsi/kernels/vms_element.hpp"

using namespace pulmo::fsi;
using namespace pulmo::fsi::kernels;

namespace {
std::array<Vec3, 8> box(double hx, double hy, double hz, const Vec3& origin = Vec3::Zero()) {
  std::array<Vec3, 8> x;
  for (int a = 0; a < 8; ++a) {
    const Vec3 c = hex_corner(a);
    x[a] = origin + Vec3(hx * c[0], hy * c[1], hz * c[2]);
  }
  return x;
}
}  // namespace

TEST(FsiKernels, ShapeFunctionsPartitionUnityAndInterpolateLinears) {
  for (const auto& xi : {Vec3(0.1, 0.7, 0.3), Vec3(0.5, 0.5, 0.5), Vec3(0.9, 0.05, 0.6)}) {
    const auto n = hex_shape(xi);
    const auto g = hex_shape_gradients(xi);
    double sum = 0;
    Vec3 gsum = Vec3::Zero(), interp = Vec3::Zero();
    for (int a = 0; a < 8; ++a) {
      sum += n[a];
      gsum += g[a];
      interp += n[a] * hex_corner(a);
    }
    EXPECT_NEAR(sum, 1.0, 1e-14);
    EXPECT_NEAR(gsum.norm(), 0.0, 1e-14);
    EXPECT_NEAR((interp - xi).norm(), 0.0, 1e-14);
  }
  for (int a = 0; a < 8; ++a)
    for (int b = 0; b < 8; ++b) EXPECT_NEAR(hex_shape(hex_corner(a))[b], a == b ? 1.0 : 0.0, 1e-15);
}

TEST(FsiKernels, ScaledCubeHasMetricIdentityOverHSquared) {
  const double h = 0.003;
  const auto geo = hex_geometry(box(h, h, h, Vec3(1, 2, 3)), Vec3(0.3, 0.6, 0.2));
  EXPECT_NEAR(geo.det_j, h * h * h, 1e-20);
  EXPECT_NEAR((geo.metric - Mat3::Identity() / (h * h)).norm() * h * h, 0.0, 1e-12);
  EXPECT_NEAR(geo.metric_g.squaredNorm() * h * h, 3.0, 1e-12);
}

TEST(FsiKernels, MassMatrixSumsToVolume) {
  // A sheared, non-affine hexahedron.
  auto x = box(0.01, 0.02, 0.015);
  x[6] += Vec3(0.002, -0.001, 0.003);
  x[1] += Vec3(0.0, 0.001, 0.0);
  const auto m = hex_mass_matrix(x);
  double sum = 0;
  for (double v : m) sum += v;
  double volume = 0;
  for (const auto& qp : hex_gauss_2x2x2()) volume += hex_geometry(x, qp.xi).det_j * qp.weight;
  EXPECT_NEAR(sum, volume, 1e-15);
  const auto mb = hex_mass_matrix(box(0.01, 0.02, 0.015));
  double sb = 0;
  for (double v : mb) sb += v;
  EXPECT_NEAR(sb, 0.01 * 0.02 * 0.015, 1e-18);
}

TEST(FsiKernels, TauMIncludesEveryTerm) {
  FluidCoefficients k;
  k.density = 1000;
  k.viscosity = 0.004;
  k.dt = 1e-3;
  const double h = 0.001;
  const Mat3 g = Mat3::Identity() / (h * h);
  const Vec3 w(0.5, 0, 0);
  const double expected = 1.0 / std::sqrt(1e6 / 1e-6 + 1e6 * 0.25 / (h * h) + 30 * 16e-6 * 3 / std::pow(h, 4) + 4e12);
  EXPECT_NEAR(tau_m(k, w, g, 2e6) / expected, 1.0, 1e-12);
}

TEST(FsiKernels, StokesElementAnnihilatesConstantsAndPressureRowsSignCorrect) {
  // A constant velocity field has no viscous or divergence residual: with rho/dt removed
  // (tiny density), K applied to a constant velocity is ~0 in every row.
  FluidCoefficients k;
  k.density = 1e-12;
  k.viscosity = 1.0;
  k.dt = 1.0;
  ElementSystem es;
  std::array<Vec3, 8> u;
  u.fill(Vec3::Zero());
  assemble_vms_element(box(0.01, 0.01, 0.01), u, k, nullptr, es);
  std::array<double, element_dofs> v{};
  for (int a = 0; a < 8; ++a) v[4 * a] = 1.0;  // u = (1, 0, 0)
  for (int r = 0; r < element_dofs; ++r) {
    double s = 0;
    for (int c = 0; c < element_dofs; ++c) s += es.matrix[r * element_dofs + c] * v[c];
    EXPECT_NEAR(s, 0.0, 1e-12) << "row " << r;
  }
  // The pressure-pressure block (PSPG) is positive: p = x gives a positive energy.
  double energy = 0;
  std::array<double, element_dofs> p{};
  const auto x = box(0.01, 0.01, 0.01);
  for (int a = 0; a < 8; ++a) p[4 * a + 3] = x[a][0];
  for (int r = 0; r < element_dofs; ++r)
    for (int c = 0; c < element_dofs; ++c)
      if (r % 4 == 3 && c % 4 == 3) energy += p[r] * es.matrix[r * element_dofs + c] * p[c];
  EXPECT_GT(energy, 0.0);
}

TEST(FsiKernels, NeumannFaceTractionIsMinusPressureTimesOutwardNormal) {
  std::array<Vec3, 4> x = {Vec3(0, 0, 0), Vec3(0.02, 0, 0), Vec3(0.02, 0.01, 0), Vec3(0, 0.01, 0)};  // normal +z
  std::array<Vec3, 4> u;
  u.fill(Vec3::Zero());
  FaceSystem fs;
  assemble_neumann_face(x, u, 100.0, {1.0}, 1000.0, fs);
  double fz = 0;
  for (int a = 0; a < 4; ++a) fz += fs.rhs[4 * a + 2];
  EXPECT_NEAR(fz, -100.0 * 0.02 * 0.01, 1e-12);
  // Backflow (u.n < 0) adds beta rho |u.n| to the velocity block; outflow adds nothing.
  for (auto& v : u) v = Vec3(0, 0, -0.5);
  assemble_neumann_face(x, u, 0.0, {1.0}, 1000.0, fs);
  double sum = 0;
  for (int a = 0; a < 4; ++a)
    for (int b = 0; b < 4; ++b) sum += fs.matrix[(4 * a) * face_dofs + 4 * b];
  EXPECT_NEAR(sum, 1000.0 * 0.5 * 0.02 * 0.01, 1e-12);
  for (auto& v : u) v = Vec3(0, 0, 0.5);
  assemble_neumann_face(x, u, 0.0, {1.0}, 1000.0, fs);
  sum = 0;
  for (double v : fs.matrix) sum += std::abs(v);
  EXPECT_EQ(sum, 0.0);
}

// The optimised kernel (node-pair sums, one scatter per cell) against the
// first, term-by-term implementation: a distorted hexahedron, a swirling u^{n-1}, with
// and without valve terms, both viscous forms, with and without SUPG-PSPG. Same terms,
// another summation order: agreement to rounding (1e-12 of the largest entry).
TEST(FsiKernels, OptimisedElementKernelMatchesReference) {
  std::array<Vec3, 8> x = box(2e-3, 1.5e-3, 2.5e-3, Vec3(0.01, -0.02, 0.03));
  for (int a = 0; a < 8; ++a) x[a] += 2e-4 * Vec3(std::sin(3.0 * a), std::cos(5.0 * a), std::sin(7.0 * a + 1));
  std::array<Vec3, 8> u;
  for (int a = 0; a < 8; ++a) u[a] = Vec3(0.3 * std::sin(a + 1.0), -0.2 * std::cos(2.0 * a), 0.8 + 0.1 * a);
  ResistiveData valve;
  valve.active = true;
  for (int q = 0; q < 8; ++q) {
    valve.sigma[q] = 4e6 * (1 + std::sin(q));
    valve.sigma_u_gamma[q] = valve.sigma[q] * Vec3(0.01 * q, -0.02, 0.05);
  }
  std::array<Vec3, 8> h;  // a BDF2 history velocity, unlike u
  for (int a = 0; a < 8; ++a) h[a] = Vec3(-0.1 * std::cos(a + 2.0), 0.4 * std::sin(3.0 * a), 0.6 - 0.05 * a);
  for (int variant = 0; variant < 16; ++variant) {
    FluidCoefficients k;
    k.symmetric_viscous = variant & 1;
    k.supg_pspg = variant & 2;
    const ResistiveData* v = (variant & 4) ? &valve : nullptr;
    const bool bdf2 = variant & 8;
    if (bdf2) k.mass_factor = 1.4;  // a0 of a step 2/3 of the one before
    ElementSystem fast, ref, kept;
    assemble_vms_element(x, u, k, v, fast, bdf2 ? &h : nullptr);
    assemble_vms_element_reference(x, u, k, v, ref, bdf2 ? &h : nullptr);
    // The kernel from a geometry computed beforehand (the assembly keeps it) is the same
    // arithmetic: bitwise equal.
    assemble_vms_element(cell_geometry(x), u, k, v, kept, bdf2 ? &h : nullptr);
    ASSERT_EQ(kept.matrix, fast.matrix) << "variant " << variant;
    ASSERT_EQ(kept.rhs, fast.rhs) << "variant " << variant;
    double scale = 0, rscale = 0;
    for (double e : ref.matrix) scale = std::max(scale, std::abs(e));
    for (double e : ref.rhs) rscale = std::max(rscale, std::abs(e));
    for (int i = 0; i < element_dofs * element_dofs; ++i)
      ASSERT_NEAR(fast.matrix[i], ref.matrix[i], 1e-12 * scale) << "variant " << variant << " entry " << i;
    for (int i = 0; i < element_dofs; ++i)
      ASSERT_NEAR(fast.rhs[i], ref.rhs[i], 1e-12 * rscale) << "variant " << variant << " rhs " << i;
  }
}

// BDF2 enters the element through a0 and the history velocity only: with a0 = 1 and h = u
// the system is BDF1's bit for bit; a0 scales the mass term rho a0 / dt (N_a N_b on the
// velocity diagonal, and its SUPG and PSPG images), h the rhs's rho / dt part.
TEST(FsiKernels, Bdf2TermsReduceToBdf1AndScaleTheMassTerm) {
  std::array<Vec3, 8> x = box(2e-3, 1.5e-3, 2.5e-3, Vec3(0.01, -0.02, 0.03));
  std::array<Vec3, 8> u, zero;
  for (int a = 0; a < 8; ++a) u[a] = Vec3(0.3 * std::sin(a + 1.0), -0.2 * std::cos(2.0 * a), 0.8 + 0.1 * a);
  zero.fill(Vec3::Zero());
  FluidCoefficients k;
  ElementSystem bdf1, same;
  assemble_vms_element(x, u, k, nullptr, bdf1);
  assemble_vms_element(x, u, k, nullptr, same, &u);
  EXPECT_EQ(bdf1.matrix, same.matrix);
  EXPECT_EQ(bdf1.rhs, same.rhs);
  // Without stabilisation, a0 = 1 + s adds s rho / dt M to each velocity block and h = 0
  // removes the whole rhs (no traction here): the Galerkin mass matrix, exactly.
  k.supg_pspg = false;
  ElementSystem base, heavier;
  assemble_vms_element(x, u, k, nullptr, base, &zero);
  k.mass_factor = 1.5;
  assemble_vms_element(x, u, k, nullptr, heavier, &zero);
  const auto mass = hex_mass_matrix(x);
  const double scale = 0.5 * k.density / k.dt;
  for (int a = 0; a < 8; ++a)
    for (int b = 0; b < 8; ++b)
      for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) {
          const int e = (4 * a + i) * element_dofs + 4 * b + j;
          const double expected = i == j && i < 3 ? scale * mass[8 * a + b] : 0.0;
          ASSERT_NEAR(heavier.matrix[e] - base.matrix[e], expected, 1e-12 * scale * mass[0]) << a << b << i << j;
        }
  for (double r : base.rhs) EXPECT_EQ(r, 0.0);
}

// The leaflet-velocity part of the rhs (implicit valve coupling): the full
// element rhs is linear in u_Gamma, so rhs(u_Gamma) - rhs(0) must equal
// valve_velocity_rhs, with and without SUPG-PSPG (1e-12 of the largest entry).
TEST(FsiKernels, ValveVelocityRhsIsTheLeafletVelocityPartOfTheRhs) {
  std::array<Vec3, 8> x = box(2e-3, 1.5e-3, 2.5e-3, Vec3(0.01, -0.02, 0.03));
  for (int a = 0; a < 8; ++a) x[a] += 2e-4 * Vec3(std::sin(3.0 * a), std::cos(5.0 * a), std::sin(7.0 * a + 1));
  std::array<Vec3, 8> u;
  for (int a = 0; a < 8; ++a) u[a] = Vec3(0.3 * std::sin(a + 1.0), -0.2 * std::cos(2.0 * a), 0.8 + 0.1 * a);
  ResistiveData moving, still;
  moving.active = still.active = true;
  for (int q = 0; q < 8; ++q) {
    moving.sigma[q] = still.sigma[q] = 4e6 * (1 + std::sin(q));
    moving.sigma_u_gamma[q] = moving.sigma[q] * Vec3(0.01 * q, -0.02, 0.05);
  }
  for (bool supg : {false, true}) {
    FluidCoefficients k;
    k.supg_pspg = supg;
    ElementSystem with, without;
    assemble_vms_element(x, u, k, &moving, with);
    assemble_vms_element(x, u, k, &still, without);
    const auto part = valve_velocity_rhs(x, u, k, moving);
    double scale = 0;
    for (double e : part) scale = std::max(scale, std::abs(e));
    ASSERT_GT(scale, 0);
    for (int i = 0; i < element_dofs; ++i)
      EXPECT_NEAR(with.rhs[i] - without.rhs[i], part[i], 1e-12 * scale) << "supg " << supg << " rhs " << i;
  }
}

// The pressure-space matrices of the PCD Schur approximation (solve/pcd_pc.hpp) on a
// distorted cell: the Laplacian is symmetric with zero row sums (constants in its kernel),
// the mass sums to the volume, the convection is skew-symmetric and, for a constant w,
// p^T N q is int q (w.grad p) for linear p and q; the valve weights the Laplacian by
// m / (m + sigma), exactly so for a sigma constant over the cell.
TEST(FsiKernels, PressureElementMatricesHaveTheirIdentities) {
  std::array<Vec3, 8> x = box(2e-3, 1.5e-3, 2.5e-3);
  for (int a = 0; a < 8; ++a) x[a] += 1e-4 * Vec3(std::sin(3.0 * a), std::cos(5.0 * a), 0.0);
  const Vec3 w(0.3, -0.2, 0.5);
  std::array<Vec3, 8> ws;
  ws.fill(w);
  const auto e = pressure_element(x, ws, nullptr, 1e5);
  double volume = 0, scale = 0;
  for (int i = 0; i < 64; ++i) {
    volume += e.mass[i];
    scale = std::max(scale, std::abs(e.laplacian[i]));
  }
  const auto m = hex_mass_matrix(x);
  double exact_volume = 0;
  for (double v : m) exact_volume += v;
  EXPECT_NEAR(volume, exact_volume, 1e-14);
  for (int a = 0; a < 8; ++a) {
    double row = 0;
    for (int b = 0; b < 8; ++b) {
      row += e.laplacian[8 * a + b];
      EXPECT_NEAR(e.laplacian[8 * a + b], e.laplacian[8 * b + a], 1e-12 * scale);
      EXPECT_EQ(e.weighted_laplacian[8 * a + b], e.laplacian[8 * a + b]);
      EXPECT_NEAR(e.convection[8 * a + b], -e.convection[8 * b + a], 1e-15);
    }
    EXPECT_NEAR(row, 0.0, 1e-12 * scale);
  }
  // p = x (the nodal x coordinates), q = 1: p^T N^T 1 = sum_ab N_ab p_b = int (1/2)(w.grad x) - int (1/2) x (w.grad 1)
  // = w_x V / 2.
  double pnq = 0;
  for (int a = 0; a < 8; ++a)
    for (int b = 0; b < 8; ++b) pnq += e.convection[8 * a + b] * x[b][0];
  EXPECT_NEAR(pnq, 0.5 * w[0] * exact_volume, 1e-12 * exact_volume);
  ResistiveData valve;
  valve.active = true;
  valve.sigma.fill(3e5);
  const auto ev = pressure_element(x, ws, &valve, 1e5);
  for (int i = 0; i < 64; ++i) EXPECT_NEAR(ev.weighted_laplacian[i], 0.25 * e.laplacian[i], 1e-12 * scale);
}
