#pragma once
// Dormand-Prince 8(5,3) with its 7th-order dense output, as an Odeint dense-output stepper
// over tether::State (the interface of odeint::dense_output_runge_kutta: initialize, do_step,
// calc_state, current_/previous_state, current_/previous_time, current_time_step).
//
// Method: the explicit 12-stage pair of order 8 of Dormand & Prince, with Hairer's two
// embedded estimates of orders 5 and 3; the 13th stage is f at the new point (first same as
// last, FSAL), and three more stages (14-16) of an accepted step, when it is first
// interpolated, give a continuous extension of order 7. With s = (t − t_n)/h and s' = 1 − s,
//   u(t) = r1 + s (r2 + s' (r3 + s (r4 + s' (r5 + s (r6 + s' (r7 + s r8)))))),
//   r1 = y_n, r2 = y_{n+1} − y_n, r3 = h f_n − r2, r4 = r2 − h f_{n+1} − r3,
//   r5..r8 = h Σ_j d_{4..7,j} k_j,
// which matches y_n, y_{n+1}, f_n and f_{n+1} at the ends of the step (a C¹ interpolant).
// Source of every coefficient: E. Hairer and G. Wanner's dop853.f / dop853.c (Université de
// Genève, http://www.unige.ch/~hairer/software.html; the C version as distributed with
// PyDSTool, PyDSTool/integrator/dop853.c), which implements Hairer, Nørsett & Wanner,
// Solving Ordinary Differential Equations I, 2nd ed., Springer 1993, §II.5 (the method) and
// §II.6 (dense output). The numbers are copied digit for digit; the code around them is ours.
//
// Error measure (our choice, documented): the two embedded error vectors, both times h,
//   e5 = h Σ_j (b_j − b̂_j) k_j    (5th-order embedded solution; Hairer's er_j)
//   e3 = h (Σ_j b_j k_j − b̃1 k1 − b̃9 k9 − b̃12 k12)   (3rd-order; Hairer's bhh1..3)
// are each measured by the project's error checker (tether::ErrorChecker: the max over
// components of |e_i| / (atol + rtol (|x_i| + |h| |f_i|)), the same tolerance semantics as
// the dopri5 path), and combined as Hairer does,
//   err = ‖e5‖² / sqrt(‖e5‖² + 0.01 ‖e3‖²),
// which behaves like h^8 for small h (‖e5‖ ~ h^6, ‖e3‖ ~ h^4) while the 3rd-order term keeps
// the estimate honest where the 5th-order one is accidentally small. Hairer uses the RMS norm
// over components and max(|y_n|, |y_{n+1}|) in the scale; we keep the max norm and Odeint's
// scale so that rtol and atol mean the same for every stepper of the project.
//
// Step control: the step adjuster (tether::PiStepAdjuster: Gustafsson's PI control) with
// q = 8, the order of err above, exactly as controlled_runge_kutta drives it
// (embedded_stepper.hpp): an accepted step calls increase_step(h, err, q). Hairer's
// stiffness detector is not implemented (a stiff problem shows here as a step held small, as
// with dopri5).
//
// Cost: 11 RHS calls per trial step (stages 2-12) and one more on acceptance (stage 13, the
// next step's stage 1): 12 per accepted step. The dense output's three stages (14-16) are
// computed at the step's first calc_state only, through the system object the step was taken
// with, copied into a std::function (so calc_state needs no system argument, as Odeint's
// interface has none): a step that is never interpolated (most steps of a Poincaré section)
// does not pay for them. The result is the same to the bit whichever steps are interpolated.
// Hence calc_state, although const, writes the stepper's buffers: one stepper, one thread.
// Every stage vector is allocated once, in initialize(); do_step and calc_state allocate
// nothing for a system object of at most two pointers (std::function's local buffer), as
// DenseIntegrator's counting wrapper is; a larger one passed by value is copied to the heap
// at every step.
#include <boost/numeric/odeint.hpp>

#include <array>
#include <cstddef>
#include <cmath>
#include <functional>
#include <utility>

#include "tether/embedded_stepper.hpp"
#include "tether/system.hpp"

namespace tether {

namespace dop853_coefficients {
// Nodes c_i (c1 = 0, c12 = c13 = 1; c12 and c13 are the step's end).
inline constexpr double c2 = 0.526001519587677318785587544488e-01, c3 = 0.789002279381515978178381316732e-01,
                        c4 = 0.118350341907227396726757197510e+00, c5 = 0.281649658092772603273242802490e+00,
                        c6 = 0.333333333333333333333333333333e+00, c7 = 0.25e+00,
                        c8 = 0.307692307692307692307692307692e+00, c9 = 0.651282051282051282051282051282e+00,
                        c10 = 0.6e+00, c11 = 0.857142857142857142857142857142e+00, c14 = 0.1e+00, c15 = 0.2e+00,
                        c16 = 0.777777777777777777777777777778e+00;
// Weights b_j of the 8th-order solution (b2..b5 = 0).
inline constexpr double b1 = 5.42937341165687622380535766363e-2, b6 = 4.45031289275240888144113950566e0,
                        b7 = 1.89151789931450038304281599044e0, b8 = -5.8012039600105847814672114227e0,
                        b9 = 3.1116436695781989440891606237e-1, b10 = -1.52160949662516078556178806805e-1,
                        b11 = 2.01365400804030348374776537501e-1, b12 = 4.47106157277725905176885569043e-2;
// The 3rd-order embedded weights (on k1, k9, k12).
inline constexpr double bhh1 = 0.244094488188976377952755905512e+00, bhh2 = 0.733846688281611857341361741547e+00,
                        bhh3 = 0.220588235294117647058823529412e-01;
// b_j − b̂_j of the 5th-order embedded solution.
inline constexpr double er1 = 0.1312004499419488073250102996e-01, er6 = -0.1225156446376204440720569753e+01,
                        er7 = -0.4957589496572501915214079952e+00, er8 = 0.1664377182454986536961530415e+01,
                        er9 = -0.3503288487499736816886487290e+00, er10 = 0.3341791187130174790297318841e+00,
                        er11 = 0.8192320648511571246570742613e-01, er12 = -0.2235530786388629525884427845e-01;
// The Runge-Kutta matrix a_ij (the zero entries are left out).
inline constexpr double a21 = 5.26001519587677318785587544488e-2;
inline constexpr double a31 = 1.97250569845378994544595329183e-2, a32 = 5.91751709536136983633785987549e-2;
inline constexpr double a41 = 2.95875854768068491816892993775e-2, a43 = 8.87627564304205475450678981324e-2;
inline constexpr double a51 = 2.41365134159266685502369798665e-1, a53 = -8.84549479328286085344864962717e-1,
                        a54 = 9.24834003261792003115737966543e-1;
inline constexpr double a61 = 3.7037037037037037037037037037e-2, a64 = 1.70828608729473871279604482173e-1,
                        a65 = 1.25467687566822425016691814123e-1;
inline constexpr double a71 = 3.7109375e-2, a74 = 1.70252211019544039314978060272e-1,
                        a75 = 6.02165389804559606850219397283e-2, a76 = -1.7578125e-2;
inline constexpr double a81 = 3.70920001185047927108779319836e-2, a84 = 1.70383925712239993810214054705e-1,
                        a85 = 1.07262030446373284651809199168e-1, a86 = -1.53194377486244017527936158236e-2,
                        a87 = 8.27378916381402288758473766002e-3;
inline constexpr double a91 = 6.24110958716075717114429577812e-1, a94 = -3.36089262944694129406857109825e0,
                        a95 = -8.68219346841726006818189891453e-1, a96 = 2.75920996994467083049415600797e1,
                        a97 = 2.01540675504778934086186788979e1, a98 = -4.34898841810699588477366255144e1;
inline constexpr double a101 = 4.77662536438264365890433908527e-1, a104 = -2.48811461997166764192642586468e0,
                        a105 = -5.90290826836842996371446475743e-1, a106 = 2.12300514481811942347288949897e1,
                        a107 = 1.52792336328824235832596922938e1, a108 = -3.32882109689848629194453265587e1,
                        a109 = -2.03312017085086261358222928593e-2;
inline constexpr double a111 = -9.3714243008598732571704021658e-1, a114 = 5.18637242884406370830023853209e0,
                        a115 = 1.09143734899672957818500254654e0, a116 = -8.14978701074692612513997267357e0,
                        a117 = -1.85200656599969598641566180701e1, a118 = 2.27394870993505042818970056734e1,
                        a119 = 2.49360555267965238987089396762e0, a1110 = -3.0467644718982195003823669022e0;
inline constexpr double a121 = 2.27331014751653820792359768449e0, a124 = -1.05344954667372501984066689879e1,
                        a125 = -2.00087205822486249909675718444e0, a126 = -1.79589318631187989172765950534e1,
                        a127 = 2.79488845294199600508499808837e1, a128 = -2.85899827713502369474065508674e0,
                        a129 = -8.87285693353062954433549289258e0, a1210 = 1.23605671757943030647266201528e1,
                        a1211 = 6.43392746015763530355970484046e-1;
// Stages 14-16 of the dense output (stage 13 is f at the new point).
inline constexpr double a141 = 5.61675022830479523392909219681e-2, a147 = 2.53500210216624811088794765333e-1,
                        a148 = -2.46239037470802489917441475441e-1, a149 = -1.24191423263816360469010140626e-1,
                        a1410 = 1.5329179827876569731206322685e-1, a1411 = 8.20105229563468988491666602057e-3,
                        a1412 = 7.56789766054569976138603589584e-3, a1413 = -8.298e-3;
inline constexpr double a151 = 3.18346481635021405060768473261e-2, a156 = 2.83009096723667755288322961402e-2,
                        a157 = 5.35419883074385676223797384372e-2, a158 = -5.49237485713909884646569340306e-2,
                        a1511 = -1.08347328697249322858509316994e-4, a1512 = 3.82571090835658412954920192323e-4,
                        a1513 = -3.40465008687404560802977114492e-4, a1514 = 1.41312443674632500278074618366e-1;
inline constexpr double a161 = -4.28896301583791923408573538692e-1, a166 = -4.69762141536116384314449447206e0,
                        a167 = 7.68342119606259904184240953878e0, a168 = 4.06898981839711007970213554331e0,
                        a169 = 3.56727187455281109270669543021e-1, a1613 = -1.39902416515901462129418009734e-3,
                        a1614 = 2.9475147891527723389556272149e0, a1615 = -9.15095847217987001081870187138e0;
// Dense output: r5..r8 = h Σ_j d_{4..7,j} k_j over j = 1, 6..16.
inline constexpr double d41 = -0.84289382761090128651353491142e+01, d46 = 0.56671495351937776962531783590e+00,
                        d47 = -0.30689499459498916912797304727e+01, d48 = 0.23846676565120698287728149680e+01,
                        d49 = 0.21170345824450282767155149946e+01, d410 = -0.87139158377797299206789907490e+00,
                        d411 = 0.22404374302607882758541771650e+01, d412 = 0.63157877876946881815570249290e+00,
                        d413 = -0.88990336451333310820698117400e-01, d414 = 0.18148505520854727256656404962e+02,
                        d415 = -0.91946323924783554000451984436e+01, d416 = -0.44360363875948939664310572000e+01;
inline constexpr double d51 = 0.10427508642579134603413151009e+02, d56 = 0.24228349177525818288430175319e+03,
                        d57 = 0.16520045171727028198505394887e+03, d58 = -0.37454675472269020279518312152e+03,
                        d59 = -0.22113666853125306036270938578e+02, d510 = 0.77334326684722638389603898808e+01,
                        d511 = -0.30674084731089398182061213626e+02, d512 = -0.93321305264302278729567221706e+01,
                        d513 = 0.15697238121770843886131091075e+02, d514 = -0.31139403219565177677282850411e+02,
                        d515 = -0.93529243588444783865713862664e+01, d516 = 0.35816841486394083752465898540e+02;
inline constexpr double d61 = 0.19985053242002433820987653617e+02, d66 = -0.38703730874935176555105901742e+03,
                        d67 = -0.18917813819516756882830838328e+03, d68 = 0.52780815920542364900561016686e+03,
                        d69 = -0.11573902539959630126141871134e+02, d610 = 0.68812326946963000169666922661e+01,
                        d611 = -0.10006050966910838403183860980e+01, d612 = 0.77771377980534432092869265740e+00,
                        d613 = -0.27782057523535084065932004339e+01, d614 = -0.60196695231264120758267380846e+02,
                        d615 = 0.84320405506677161018159903784e+02, d616 = 0.11992291136182789328035130030e+02;
inline constexpr double d71 = -0.25693933462703749003312586129e+02, d76 = -0.15418974869023643374053993627e+03,
                        d77 = -0.23152937917604549567536039109e+03, d78 = 0.35763911791061412378285349910e+03,
                        d79 = 0.93405324183624310003907691704e+02, d710 = -0.37458323136451633156875139351e+02,
                        d711 = 0.10409964950896230045147246184e+03, d712 = 0.29840293426660503123344363579e+02,
                        d713 = -0.43533456590011143754432175058e+02, d714 = 0.96324553959188282948394950600e+02,
                        d715 = -0.39177261675615439165231486172e+02, d716 = -0.14972683625798562581422125276e+03;
}  // namespace dop853_coefficients

// The dense-output DOP853 stepper (ErrorCheck and StepAdjust: embedded_stepper.hpp).
template <class ErrorCheck, class StepAdjust>
class Dop853Dense : public EmbeddedStepper<ErrorCheck, StepAdjust> {
  using Base = EmbeddedStepper<ErrorCheck, StepAdjust>;
  using Base::adjuster_, Base::checker_, Base::dt_, Base::t_, Base::t_old_, Base::x_, Base::x_old_;

 public:
  static constexpr unsigned short order_value = 8;        // of the solution
  static constexpr unsigned short stepper_order_value = 8;
  static constexpr unsigned short error_order_value = 7;  // err ~ h^8: the adjuster's q − 1
  static constexpr unsigned short dense_order_value = 7;  // of the continuous extension

  using Base::Base;

  // Sizes every buffer to x0 (the only allocations), and takes dt0 as the first trial step.
  void initialize(const State& x0, double t0, double dt0) {
    const Eigen::Index n = x0.size();
    this->start(x0, t0, dt0);
    y_.resize(n);
    err_.resize(n);
    for (State& k : k_) k.resize(n);
    for (State& r : r_) r.resize(n);
    dense_ready_ = true;  // no step yet: nothing to complete from stale stages
  }

  // One accepted step from current_time(); returns (previous_time(), current_time()).
  template <class System>
  std::pair<double, double> do_step(System system) {
    typename boost::numeric::odeint::unwrap_reference<System>::type& sys = system;
    rhs_ = system;  // for the dense output's stages; every step, so that it never dangles
    return this->step(sys, k_[1], [&] { return try_step(sys); });
  }

  // The continuous extension at t in [previous_time(), current_time()]. Not after a
  // do_step that threw (its trials have overwritten the stages).
  void calc_state(double t, State& x) const {
    if (!dense_ready_) complete_dense_output();
    const double s = (t - t_old_) / (t_ - t_old_), s1 = 1.0 - s;
    x = x_old_ + s * (r_[2] + s1 * (r_[3] + s * (r_[4] + s1 * (r_[5] + s * (r_[6] + s1 * (r_[7] + s * r_[8]))))));
  }

 private:
  // out = base + h Σ_j a[j] k[j] (base = nullptr: no base), in one pass over the components
  // and in the order written. Eigen's evaluators of such 12-term expression sums stayed
  // out-of-line calls (callgrind: 18% of the instructions of a reduced-model sweep). out
  // never aliases an input (ivdep).
  template <std::size_t N>
  static void combine(State& out, const State* base, double h, const double (&a)[N], const State* const (&k)[N]) {
    combine_terms(out, base, h, a, k, std::make_index_sequence<N>{});
  }
  template <std::size_t N, std::size_t... J>
  static void combine_terms(State& out, const State* base, double h, const double (&a)[N],
                            const State* const (&k)[N], std::index_sequence<J...>) {
    const std::array<const double*, N> p = {k[J]->data()...};
    double* o = out.data();
    const Eigen::Index n = out.size();
    if (base) {
      const double* b = base->data();
#pragma GCC ivdep
      for (Eigen::Index i = 0; i < n; ++i) o[i] = b[i] + h * (... + (a[J] * p[J][i]));
    } else {
#pragma GCC ivdep
      for (Eigen::Index i = 0; i < n; ++i) o[i] = h * (... + (a[J] * p[J][i]));
    }
  }

  // One trial of the step dt_ from (t_, x_): true and the step taken, or false and dt_ cut.
  template <class System>
  bool try_step(System& sys) {
    using namespace dop853_coefficients;
    if (this->cut_to_limit()) return false;
    const double h = dt_, t = t_;
    const State& x = x_;
    std::array<State, 17>& k = k_;
    combine(y_, &x, h, {a21}, {&k[1]});
    sys(y_, k[2], t + c2 * h);
    combine(y_, &x, h, {a31, a32}, {&k[1], &k[2]});
    sys(y_, k[3], t + c3 * h);
    combine(y_, &x, h, {a41, a43}, {&k[1], &k[3]});
    sys(y_, k[4], t + c4 * h);
    combine(y_, &x, h, {a51, a53, a54}, {&k[1], &k[3], &k[4]});
    sys(y_, k[5], t + c5 * h);
    combine(y_, &x, h, {a61, a64, a65}, {&k[1], &k[4], &k[5]});
    sys(y_, k[6], t + c6 * h);
    combine(y_, &x, h, {a71, a74, a75, a76}, {&k[1], &k[4], &k[5], &k[6]});
    sys(y_, k[7], t + c7 * h);
    combine(y_, &x, h, {a81, a84, a85, a86, a87}, {&k[1], &k[4], &k[5], &k[6], &k[7]});
    sys(y_, k[8], t + c8 * h);
    combine(y_, &x, h, {a91, a94, a95, a96, a97, a98}, {&k[1], &k[4], &k[5], &k[6], &k[7], &k[8]});
    sys(y_, k[9], t + c9 * h);
    combine(y_, &x, h, {a101, a104, a105, a106, a107, a108, a109}, {&k[1], &k[4], &k[5], &k[6], &k[7], &k[8], &k[9]});
    sys(y_, k[10], t + c10 * h);
    combine(y_, &x, h, {a111, a114, a115, a116, a117, a118, a119, a1110},
            {&k[1], &k[4], &k[5], &k[6], &k[7], &k[8], &k[9], &k[10]});
    sys(y_, k[11], t + c11 * h);
    combine(y_, &x, h, {a121, a124, a125, a126, a127, a128, a129, a1210, a1211},
            {&k[1], &k[4], &k[5], &k[6], &k[7], &k[8], &k[9], &k[10], &k[11]});
    sys(y_, k[12], t + h);
    // The 8th-order increment Σ b_j k_j, kept in r2 until the step is accepted.
    State& increment = r_[2];
    combine(increment, nullptr, 1.0, {b1, b6, b7, b8, b9, b10, b11, b12},
            {&k[1], &k[6], &k[7], &k[8], &k[9], &k[10], &k[11], &k[12]});

    boost::numeric::odeint::vector_space_algebra algebra;
    combine(err_, nullptr, h, {er1, er6, er7, er8, er9, er10, er11, er12},
            {&k[1], &k[6], &k[7], &k[8], &k[9], &k[10], &k[11], &k[12]});
    const double err5 = checker_.error(algebra, x, k[1], err_, h);
    combine(err_, nullptr, h, {1.0, -bhh1, -bhh2, -bhh3}, {&increment, &k[1], &k[9], &k[12]});
    const double err3 = checker_.error(algebra, x, k[1], err_, h);
    const double denominator = err5 * err5 + 0.01 * err3 * err3;
    const double err = denominator > 0.0 ? err5 * err5 / std::sqrt(denominator) : 0.0;
    if (this->rejected(h, err, error_order_value)) return false;

    // Accepted: the new point, its derivative (stage 13, the next step's k1), the dense
    // output's cheap coefficients; the rest waits for complete_dense_output.
    x_old_.swap(x_);
    x_ = x_old_ + h * increment;
    t_old_ = t;
    t_ = t + h;
    sys(x_, k[13], t_);
    r_[2] = x_ - x_old_;
    r_[3] = h * k[1] - r_[2];
    r_[4] = r_[2] - h * k[13] - r_[3];
    k[1].swap(k[13]);  // FSAL: f(t_, x_) is the next step's first stage, k[13] the step's own
    h_ = h;            // not t_ − t_old_, which differs from h in the last bit
    dense_ready_ = false;
    dt_ = adjuster_.increase_step(h, err, stepper_order_value);
    return true;
  }

  // Stages 14-16 of the last accepted step and the coefficients r5..r8 of its continuous
  // extension. After the FSAL swap the step's first stage is in k_[13] and f at its end in k_[1].
  void complete_dense_output() const {
    using namespace dop853_coefficients;
    const double h = h_, t = t_old_;
    std::array<State, 17>& k = k_;
    const State* const k1 = &k[13];
    const State* const k13 = &k[1];
    combine(y_, &x_old_, h, {a141, a147, a148, a149, a1410, a1411, a1412, a1413},
            {k1, &k[7], &k[8], &k[9], &k[10], &k[11], &k[12], k13});
    rhs_(y_, k[14], t + c14 * h);
    combine(y_, &x_old_, h, {a151, a156, a157, a158, a1511, a1512, a1513, a1514},
            {k1, &k[6], &k[7], &k[8], &k[11], &k[12], k13, &k[14]});
    rhs_(y_, k[15], t + c15 * h);
    combine(y_, &x_old_, h, {a161, a166, a167, a168, a169, a1613, a1614, a1615},
            {k1, &k[6], &k[7], &k[8], &k[9], k13, &k[14], &k[15]});
    rhs_(y_, k[16], t + c16 * h);
    combine(r_[5], nullptr, h, {d41, d46, d47, d48, d49, d410, d411, d412, d413, d414, d415, d416},
            {k1, &k[6], &k[7], &k[8], &k[9], &k[10], &k[11], &k[12], k13, &k[14], &k[15], &k[16]});
    combine(r_[6], nullptr, h, {d51, d56, d57, d58, d59, d510, d511, d512, d513, d514, d515, d516},
            {k1, &k[6], &k[7], &k[8], &k[9], &k[10], &k[11], &k[12], k13, &k[14], &k[15], &k[16]});
    combine(r_[7], nullptr, h, {d61, d66, d67, d68, d69, d610, d611, d612, d613, d614, d615, d616},
            {k1, &k[6], &k[7], &k[8], &k[9], &k[10], &k[11], &k[12], k13, &k[14], &k[15], &k[16]});
    combine(r_[8], nullptr, h, {d71, d76, d77, d78, d79, d710, d711, d712, d713, d714, d715, d716},
            {k1, &k[6], &k[7], &k[8], &k[9], &k[10], &k[11], &k[12], k13, &k[14], &k[15], &k[16]});
    dense_ready_ = true;
  }

  mutable State y_;                // a stage's argument
  State err_;                      // an error vector
  mutable std::array<State, 17> k_;  // k_[j] = stage j, 1..16 (k_[0] unused, Hairer's numbering)
  mutable std::array<State, 9> r_;   // r_[2..8]: the dense output's coefficients (r1 = y_n)
  std::function<void(const State&, State&, double)> rhs_;  // the system of the steps
  double h_ = 0.0;                   // the last accepted step
  mutable bool dense_ready_ = true;  // r_[5..8] are the last accepted step's (k_[1] = f(t_, x_): Base)
};

}  // namespace tether
