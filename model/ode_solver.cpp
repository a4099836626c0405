#include "model/ode_solver.h"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ipamacs::model {
namespace {
constexpr double kFarFuture = 1e300;  // "no stop time" (SUNDIALS 6.4 cannot clear one)
}  // namespace

void OdeOptions::validate() const {
  if (size <= 0) throw std::invalid_argument("ODE size must be positive");
  if (!(relative_tolerance > 0.0) || relative_tolerance > 0.1) {
    throw std::invalid_argument("relative tolerance must be in (0, 0.1]");
  }
  if (static_cast<int>(absolute_tolerance.size()) != size) {
    throw std::invalid_argument("need one absolute tolerance per state");
  }
  for (double a : absolute_tolerance) {
    if (!(a > 0.0)) throw std::invalid_argument("absolute tolerances must be positive");
  }
  if (root_count < 0) throw std::invalid_argument("root count must be >= 0");
  if (max_step_s < 0.0) throw std::invalid_argument("max step must be >= 0");
  if (max_steps <= 0) throw std::invalid_argument("max steps must be positive");
}

struct OdeSolver::Impl {
  OdeSystem* system = nullptr;
  int n = 0;
  SUNContext context = nullptr;
  N_Vector y = nullptr;
  N_Vector atol = nullptr;
  SUNMatrix matrix = nullptr;
  SUNLinearSolver linear_solver = nullptr;
  void* cvode = nullptr;
  std::vector<int> root_flags;
  std::string last_error;
  double t = 0.0;
  long resets = 0;
  long roots = 0;
  double initial_step = 0.0;
  OdeStats before_reset;  // CVodeReInit zeroes CVODE's counters; keep the totals

  void accumulate_counters(OdeStats& into) const {
    long v = 0;
    CVodeGetNumSteps(cvode, &v);
    into.steps += v;
    CVodeGetNumRhsEvals(cvode, &v);
    into.rhs_evaluations += v;
    CVodeGetNumJacEvals(cvode, &v);
    into.jacobian_evaluations += v;
  }

  static int rhs(sunrealtype t, N_Vector y, N_Vector ydot, void* data) {
    auto* self = static_cast<Impl*>(data);
    self->system->rhs(t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot));
    return 0;
  }
  static int jac(sunrealtype t, N_Vector y, N_Vector /*fy*/, SUNMatrix J, void* data, N_Vector,
                 N_Vector, N_Vector) {
    auto* self = static_cast<Impl*>(data);
    // SUNDIALS dense matrices are column-major with contiguous data.
    self->system->jacobian(t, N_VGetArrayPointer(y), SUNDenseMatrix_Data(J));
    return 0;
  }
  static int root(sunrealtype t, N_Vector y, sunrealtype* g, void* data) {
    auto* self = static_cast<Impl*>(data);
    self->system->roots(t, N_VGetArrayPointer(y), g);
    return 0;
  }
  static void on_error(int code, const char* module, const char* function, char* message,
                       void* data) {
    auto* self = static_cast<Impl*>(data);
    self->last_error =
        std::string(module) + "::" + function + " (" + std::to_string(code) + "): " + message;
  }

  void check(int flag, const char* what) const {
    if (flag < 0) {
      throw std::runtime_error(std::string("CVODE ") + what + " failed: " +
                               (last_error.empty() ? CVodeGetReturnFlagName(flag) : last_error));
    }
  }

  ~Impl() {
    if (cvode) CVodeFree(&cvode);
    if (linear_solver) SUNLinSolFree(linear_solver);
    if (matrix) SUNMatDestroy(matrix);
    if (atol) N_VDestroy(atol);
    if (y) N_VDestroy(y);
    if (context) SUNContext_Free(&context);
  }
};

OdeSolver::OdeSolver(OdeSystem& system, const OdeOptions& options)
    : impl_(std::make_unique<Impl>()) {
  options.validate();
  Impl& m = *impl_;
  m.system = &system;
  m.n = options.size;
  if (SUNContext_Create(nullptr, &m.context) != 0) {
    throw std::runtime_error("SUNContext_Create failed");
  }
  m.y = N_VNew_Serial(m.n, m.context);
  m.atol = N_VNew_Serial(m.n, m.context);
  m.matrix = SUNDenseMatrix(m.n, m.n, m.context);
  m.linear_solver = SUNLinSol_Dense(m.y, m.matrix, m.context);
  m.cvode = CVodeCreate(CV_BDF, m.context);
  if (!m.y || !m.atol || !m.matrix || !m.linear_solver || !m.cvode) {
    throw std::runtime_error("SUNDIALS allocation failed");
  }
  std::copy(options.absolute_tolerance.begin(), options.absolute_tolerance.end(),
            N_VGetArrayPointer(m.atol));
  N_VConst(0.0, m.y);
  m.check(CVodeSetErrHandlerFn(m.cvode, &Impl::on_error, &m), "SetErrHandlerFn");
  m.check(CVodeInit(m.cvode, &Impl::rhs, 0.0, m.y), "Init");
  m.check(CVodeSetUserData(m.cvode, &m), "SetUserData");
  m.check(CVodeSVtolerances(m.cvode, options.relative_tolerance, m.atol), "SVtolerances");
  m.check(CVodeSetLinearSolver(m.cvode, m.linear_solver, m.matrix), "SetLinearSolver");
  m.check(CVodeSetJacFn(m.cvode, &Impl::jac), "SetJacFn");
  m.check(CVodeSetMaxNumSteps(m.cvode, options.max_steps), "SetMaxNumSteps");
  if (options.max_step_s > 0.0) {
    m.check(CVodeSetMaxStep(m.cvode, options.max_step_s), "SetMaxStep");
  }
  if (options.root_count > 0) {
    m.check(CVodeRootInit(m.cvode, options.root_count, &Impl::root), "RootInit");
    // A root function that is exactly zero at a restart is not a crossing; the
    // caller resolves such boundary cases itself. Silence CVODE's warning about it.
    m.check(CVodeSetNoInactiveRootWarn(m.cvode), "SetNoInactiveRootWarn");
  }
  m.root_flags.assign(options.root_count, 0);
  m.initial_step = options.initial_step_s;
}

OdeSolver::~OdeSolver() = default;
OdeSolver::OdeSolver(OdeSolver&&) noexcept = default;
OdeSolver& OdeSolver::operator=(OdeSolver&&) noexcept = default;

void OdeSolver::reset(double t, const double* y) {
  Impl& m = *impl_;
  std::copy(y, y + m.n, N_VGetArrayPointer(m.y));
  m.accumulate_counters(m.before_reset);
  m.check(CVodeReInit(m.cvode, t, m.y), "ReInit");
  if (m.initial_step > 0.0) m.check(CVodeSetInitStep(m.cvode, m.initial_step), "SetInitStep");
  m.t = t;
  ++m.resets;
}

void OdeSolver::set_root_directions(const int* directions) {
  Impl& m = *impl_;
  if (m.root_flags.empty()) return;
  // CVODE takes a non-const pointer but only reads it.
  m.check(CVodeSetRootDirection(m.cvode, const_cast<int*>(directions)), "SetRootDirection");
}

OdeSolver::Result OdeSolver::advance(double t_stop, double* y, bool land_exactly) {
  Impl& m = *impl_;
  Result result;
  // CVODE refuses an interval below a few ulps of t; such a sliver changes nothing.
  const double sliver = 1e-12 * std::max(1.0, std::fabs(t_stop));
  if (t_stop - m.t <= sliver) {
    std::copy(N_VGetArrayPointer(m.y), N_VGetArrayPointer(m.y) + m.n, y);
    result.t = m.t;
    return result;
  }
  // The integrator may already have stepped past t_stop (after an interpolated
  // output); then t_stop is served by interpolation, which is exact for the
  // system as it was, and no stop time may be set behind the integrator.
  sunrealtype t_internal = m.t;
  CVodeGetCurrentTime(m.cvode, &t_internal);
  const bool stop = land_exactly && t_stop > t_internal;
  m.check(CVodeSetStopTime(m.cvode, stop ? t_stop : kFarFuture), "SetStopTime");
  sunrealtype t_reached = m.t;
  const int flag = CVode(m.cvode, t_stop, m.y, &t_reached, CV_NORMAL);
  m.check(flag, "integration");
  std::copy(N_VGetArrayPointer(m.y), N_VGetArrayPointer(m.y) + m.n, y);
  m.t = t_reached;
  result.t = t_reached;
  if (flag == CV_ROOT_RETURN) {
    result.root = true;
    ++m.roots;
    m.check(CVodeGetRootInfo(m.cvode, m.root_flags.data()), "GetRootInfo");
  } else if (flag == CV_TSTOP_RETURN || flag == CV_SUCCESS) {
    result.t = t_stop;  // landed exactly on the stop time
    m.t = t_stop;
  }
  return result;
}

const std::vector<int>& OdeSolver::root_flags() const { return impl_->root_flags; }

OdeStats OdeSolver::stats() const {
  const Impl& m = *impl_;
  OdeStats s = m.before_reset;
  m.accumulate_counters(s);
  s.resets = m.resets;
  s.roots = m.roots;
  return s;
}

int OdeSolver::size() const { return impl_->n; }

}  // namespace ipamacs::model
