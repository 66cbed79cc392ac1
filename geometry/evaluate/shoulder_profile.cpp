#include "geometry/evaluate/shoulder_profile.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <limits>
#include <numbers>

namespace crownprep::geo {
namespace {

enum class Label : char { Horizontal, Vertical, Other };

struct Resampled {
    std::vector<Eigen::Vector2d> q;  ///< uniform in arc length
    std::vector<double> d;           ///< distance to the original surface
    double step = 0.01;
};

Resampled resample(const std::vector<Eigen::Vector2d>& p, const std::vector<double>& dist,
                   double step) {
    Resampled r;
    r.step = step;
    if (p.empty()) return r;
    r.q.push_back(p[0]);
    r.d.push_back(dist[0]);
    double carry = 0.0;  // arc length already walked past the last sample
    for (std::size_t i = 0; i + 1 < p.size(); ++i) {
        const double len = (p[i + 1] - p[i]).norm();
        double s = step - carry;
        while (s <= len) {
            const double t = len > 0.0 ? s / len : 0.0;
            r.q.push_back(p[i] + t * (p[i + 1] - p[i]));
            r.d.push_back(dist[i] + t * (dist[i + 1] - dist[i]));
            s += step;
        }
        carry = len - (s - step);
    }
    return r;
}

Line2 fit_range(const std::vector<Eigen::Vector2d>& q, int i0, int i1) {
    Line2 l;
    const int n = i1 - i0;
    if (n <= 0) return l;
    Eigen::Vector2d c = Eigen::Vector2d::Zero();
    for (int i = i0; i < i1; ++i) c += q[i];
    c /= n;
    l.point = c;
    if (n < 2) return l;
    Eigen::Matrix2d C = Eigen::Matrix2d::Zero();
    for (int i = i0; i < i1; ++i) {
        const Eigen::Vector2d d = q[i] - c;
        C += d * d.transpose();
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(C);
    l.direction = es.eigenvectors().col(1).normalized();
    l.rms_mm = std::sqrt(std::max(0.0, es.eigenvalues()(0)) / n);
    l.length_mm = (q[i1 - 1] - q[i0]).norm();
    return l;
}

double residual(const Line2& l, const Eigen::Vector2d& p) {
    const Eigen::Vector2d d = p - l.point;
    return std::abs(d.x() * l.direction.y() - d.y() * l.direction.x());
}

// A line fitted to the straight part of samples [a, b): the flattest window of `seed_n` samples
// (smallest RMS) seeds it; then the interval grows over samples within tolerance of the line
// (skipping gaps of a few outliers, so a noisy scan does not stop it) and the line is refitted.
// Rounded ends (a fillet, a chamfer's edge) fall outside the tolerance and are left out.
// `prefer_window` > 0: seed only in the last that many samples (the root next to the margin);
// < 0: only in the first −prefer_window samples (the occlusal surface next to the wall).
// `first_straight` > 0: the first window (from the start) whose RMS is below it seeds the fit,
// rather than the flattest one (the wall: the straight part that rises from the ledge, however
// short, not a straighter cusp slope further up).
struct FitTolerance {
    double min_mm = 0.003;
    double sigma_mm = 0.0;  ///< surface noise
    int max_gap = 15;       ///< samples
    double tolerance() const { return std::max(min_mm, 3.0 * sigma_mm); }
};

Line2 fit_straight_part(const std::vector<Eigen::Vector2d>& q, int a, int b, int seed_n,
                        const FitTolerance& ft, int* first = nullptr, int* last = nullptr,
                        int prefer_window = 0, double first_straight = 0.0) {
    Line2 none;
    if (b - a < 2) return none;
    seed_n = std::clamp(seed_n, 2, b - a);
    int lo = a, hi = b;  // the seed window lies in [lo, hi)
    if (prefer_window > 0) lo = std::max(a, b - prefer_window);
    if (prefer_window < 0) hi = std::min(b, a - prefer_window);
    if (hi - lo < seed_n) {
        lo = std::max(a, std::min(lo, hi - seed_n));
        hi = std::min(b, lo + seed_n);
    }
    int best = lo;
    double best_rms = std::numeric_limits<double>::infinity();
    const int stride = std::max(1, seed_n / 4);
    for (int s = lo; s + seed_n <= hi; s += stride) {
        const Line2 l = fit_range(q, s, s + seed_n);
        if (l.rms_mm < best_rms) {
            best_rms = l.rms_mm;
            best = s;
        }
        if (first_straight > 0.0 && l.rms_mm <= first_straight) break;
    }
    // A wall shorter than the seed window (a short abutment under a steep cusp slope, whose
    // straight facets would qualify first): shorter seeds, each scanned from the start, with the
    // RMS limit scaled by the window length squared (an arc's RMS about its chord grows so, so a
    // fillet's or chamfer's arc does not qualify); the earliest straight window wins. Only on
    // clean surfaces: noise of σ would make any short window look straight.
    if (first_straight > 0.0) {
        int earliest = best_rms <= first_straight ? best : hi;
        for (const int n2 : {seed_n * 2 / 3, seed_n / 2}) {
            const double ratio = static_cast<double>(n2) / seed_n;
            const double limit = first_straight * ratio * ratio;
            if (n2 < 5 || limit < 2.0 * ft.sigma_mm) break;
            for (int s = lo; s + n2 <= hi && s < earliest; ++s)
                if (fit_range(q, s, s + n2).rms_mm <= limit) {
                    earliest = s;
                    best = s;
                    seed_n = n2;
                    break;
                }
        }
    }
    int i0 = best, i1 = best + seed_n;
    Line2 line = fit_range(q, i0, i1);
    const int max_gap = ft.max_gap;
    // The tolerance comes from the surface noise, not from the fit: on an arc the fit's RMS grows
    // with its length (and a curved seed's is large already) and would let it swallow the curve.
    const double tol = ft.tolerance();
    for (int iter = 0; iter < 3; ++iter) {
        int gap = 0, j = i1;
        for (int k = i1; k < b; ++k) {
            if (residual(line, q[k]) <= tol) {
                j = k + 1;
                gap = 0;
            } else if (++gap > max_gap) {
                break;
            }
        }
        i1 = j;
        gap = 0;
        j = i0;
        for (int k = i0 - 1; k >= a; --k) {
            if (residual(line, q[k]) <= tol) {
                j = k;
                gap = 0;
            } else if (++gap > max_gap) {
                break;
            }
        }
        i0 = j;
        line = fit_range(q, i0, i1);
    }
    if (first) *first = i0;
    if (last) *last = i1;
    return line;
}

}  // namespace

Line2 fit_line_2d(const std::vector<Eigen::Vector2d>& points) {
    if (points.empty()) return Line2{};
    return fit_range(points, 0, static_cast<int>(points.size()));
}

bool intersect_lines(const Line2& a, const Line2& b, double min_angle_rad, Eigen::Vector2d& out) {
    const double cross = a.direction.x() * b.direction.y() - a.direction.y() * b.direction.x();
    if (std::abs(cross) < std::sin(min_angle_rad)) return false;
    const Eigen::Vector2d d = b.point - a.point;
    const double s = (d.x() * b.direction.y() - d.y() * b.direction.x()) / cross;
    out = a.point + s * a.direction;
    return out.allFinite();
}

void measure_shoulder_profile(ShoulderSection& sec, const std::vector<double>& distance_mm,
                              double tol, const ProfileOptions& opt) {
    sec.valid = false;
    sec.note.clear();
    if (sec.profile.size() < 3 || distance_mm.size() != sec.profile.size()) {
        sec.note = "the section cut too little of the surface";
        return;
    }
    const Resampled r = resample(sec.profile, distance_mm, opt.sample_step_mm);
    const auto& q = r.q;
    const int K = static_cast<int>(q.size());
    auto samples = [&](double mm) {
        return std::max(1, static_cast<int>(std::lround(mm / r.step)));
    };
    if (K < 10) {
        sec.note = "the profile is shorter than 0.1 mm";
        return;
    }

    // Departure from the original surface: the first sample that stays above the tolerance for
    // 0.05 mm (a lone noisy sample on the root does not count).
    const int persist = samples(0.05);
    int k0 = -1;
    for (int k = 0; k + persist <= K && k0 < 0; ++k) {
        bool ok = true;
        for (int j = k; j < k + persist && ok; ++j) ok = r.d[j] > tol;
        if (ok) k0 = k;
    }
    if (k0 < 0) {
        sec.note = "the section never leaves the original surface";
        return;
    }

    // Direction labels from a chord of ±tangent_window around each sample.
    const int w = samples(opt.tangent_window_mm);
    std::vector<Label> label(K);
    for (int k = 0; k < K; ++k) {
        const Eigen::Vector2d d = q[std::min(K - 1, k + w)] - q[std::max(0, k - w)];
        const double psi = std::atan2(d.y(), d.x());
        if (std::abs(psi) < opt.horizontal_limit_rad)
            label[k] = Label::Horizontal;
        else if (psi > 0.0 && psi <= 0.75 * std::numbers::pi)
            label[k] = Label::Vertical;
        else
            label[k] = Label::Other;
    }
    const int run = samples(opt.min_run_mm);
    const FitTolerance ft{opt.fit_tolerance_mm, opt.noise_sigma_mm, samples(opt.fit_gap_mm)};
    auto run_starts = [&](int from, Label want) {
        for (int k = from; k + run <= K; ++k) {
            bool ok = true;
            for (int j = k; j < k + run && ok; ++j) ok = label[j] == want;
            if (ok) return k;
        }
        return -1;
    };
    const int k1 = run_starts(k0, Label::Vertical);
    if (k1 < 0) {
        sec.note = "no axial wall found above the margin";
        return;
    }
    int k2 = run_starts(k1 + run, Label::Horizontal);
    const bool has_occlusal = k2 >= 0;
    if (!has_occlusal) k2 = K;

    // Root: the straight part of the last root_window before the departure.
    bool root_ok = false;
    if (k0 >= samples(0.1)) {
        const int a = std::max(0, k0 - samples(opt.root_window_mm));
        sec.root_line = fit_straight_part(q, a, k0, samples(0.25), ft, nullptr, nullptr,
                                          samples(opt.root_window_mm));
        if (sec.root_line.direction.y() < 0.0) sec.root_line.direction = -sec.root_line.direction;
        root_ok = sec.root_line.length_mm > 0.05;
    }
    // Ledge.
    bool ledge_ok = false;
    if (k1 - k0 >= samples(opt.min_ledge_mm)) {
        sec.ledge_line =
            fit_straight_part(q, k0, k1, samples(std::min(0.3, 0.5 * (k1 - k0) * r.step)), ft);
        if (sec.ledge_line.direction.x() < 0.0)
            sec.ledge_line.direction = -sec.ledge_line.direction;
        // A flat ledge: its straight part spans half the run or 0.3 mm. A chamfer or a rounded
        // shoulder is an arc, whose "flattest part" is only a tangent somewhere on it; the design
        // refers to the horizontal plane through the margin there (handled below).
        const double run_mm = (k1 - k0) * r.step;
        ledge_ok =
            sec.ledge_line.length_mm >= std::max(opt.min_ledge_mm, std::min(0.3, 0.5 * run_mm)) &&
            sec.ledge_line.rms_mm <= 0.5 * ft.tolerance();
    }
    // Wall: the straight part that rises from the ledge, so it is seeded near the run's start
    // (past a fillet or a chamfer's arc): a steep cusp slope above a short wall also rises
    // "vertically" and must not be taken for it.
    int wall_first = k1, wall_last = k2;
    const int wall_run = k2 - k1;
    sec.wall_line = fit_straight_part(q, k1, k2, samples(std::min(0.3, 0.5 * wall_run * r.step)),
                                      ft, &wall_first, &wall_last,
                                      -std::max(samples(0.8), static_cast<int>(0.4 * wall_run)),
                                      std::max(0.25 * ft.tolerance(), 2.0 * ft.sigma_mm));
    if (sec.wall_line.direction.y() < 0.0) sec.wall_line.direction = -sec.wall_line.direction;

    // Outer margin: where the ledge line, extended outward, meets the original surface: the margin
    // is where the preparation leaves the original tooth (exact for a ledge built from a point on
    // the surface; the virtual sharp outer corner for a rounded or worn edge). Without the original
    // profile, or when the ledge misses it, the root line's intersection, else the departure point.
    const Eigen::Vector2d departure = q[k0];
    std::string notes;
    sec.outer_margin = departure;
    const Line2 along =
        ledge_ok ? sec.ledge_line : Line2{departure, Eigen::Vector2d::UnitX(), 0.0, 0.0};
    bool outer_ok = false;
    {
        double best = opt.max_margin_offset_mm;
        const auto& op = sec.original_profile;
        const Eigen::Vector2d n(-along.direction.y(), along.direction.x());
        for (std::size_t i = 0; i + 1 < op.size(); ++i) {
            const double da = (op[i] - along.point).dot(n), db = (op[i + 1] - along.point).dot(n);
            if ((da > 0.0) == (db > 0.0) || da == db) continue;
            const Eigen::Vector2d x = op[i] + (da / (da - db)) * (op[i + 1] - op[i]);
            const double dist = (x - departure).norm();
            if (dist < best) {
                best = dist;
                sec.outer_margin = x;
                outer_ok = true;
            }
        }
    }
    if (!outer_ok && root_ok) {
        Eigen::Vector2d x;
        if (intersect_lines(sec.root_line, along, 25.0 * std::numbers::pi / 180.0, x) &&
            (x - departure).norm() < opt.max_margin_offset_mm) {
            sec.outer_margin = x;
            outer_ok = true;
        }
    }
    if (!outer_ok) notes += "outer margin at the departure point; ";
    if (!ledge_ok) {
        sec.ledge_line = Line2{sec.outer_margin, Eigen::Vector2d::UnitX(), 0.0, 0.0};
        notes +=
            "no flat ledge (chamfer or rounded shoulder): the plane through the margin ⊥ axis; ";
    }
    if (!intersect_lines(sec.ledge_line, sec.wall_line, 20.0 * std::numbers::pi / 180.0,
                         sec.inner_turning)) {
        sec.note = notes + "the ledge and the wall are nearly parallel";
        return;
    }

    // Occlusal boundary: where the wall meets the occlusal surface. The occlusal line is fitted to
    // the surface right next to the wall's top (cusp slopes further in would tilt it), and its
    // intersection with the wall is used only near the wall's end (within the rounded transition,
    // if any); otherwise the end of the wall's straight part is the feature point.
    const Eigen::Vector2d wall_end = q[std::max(k1, wall_last - 1)];
    bool occl_ok = false;
    if (has_occlusal) {
        const int e = std::min(K, k2 + samples(opt.occlusal_window_mm));
        if (e - k2 >= samples(0.1)) {
            int occl_first = k2;
            sec.occlusal_line =
                fit_straight_part(q, k2, e, samples(std::min(0.2, 0.5 * (e - k2) * r.step)), ft,
                                  &occl_first, nullptr, -samples(0.25));
            sec.occlusal_start = q[occl_first];
            if (sec.occlusal_line.direction.x() < 0.0)
                sec.occlusal_line.direction = -sec.occlusal_line.direction;
            Eigen::Vector2d x;
            const double reach = std::min((q[k2] - wall_end).norm() + 0.1, 1.0);
            if (intersect_lines(sec.wall_line, sec.occlusal_line, 15.0 * std::numbers::pi / 180.0,
                                x) &&
                x.y() > sec.inner_turning.y() && (x - wall_end).norm() <= reach) {
                sec.occlusal_boundary = x;
                occl_ok = true;
            }
        }
    }
    if (!occl_ok) sec.occlusal_boundary = wall_end;
    if (!has_occlusal) sec.occlusal_start = sec.occlusal_boundary;

    sec.shoulder_width_mm = sec.inner_turning.x() - sec.outer_margin.x();
    sec.wall_angle_rad = std::atan2(sec.wall_line.direction.x(), sec.wall_line.direction.y());
    sec.ledge_angle_rad = std::atan2(sec.ledge_line.direction.y(), sec.ledge_line.direction.x());

    // Block-out in this section: how far a higher point of the wall stands out over a lower one.
    double undercut = 0.0, min_u = std::numeric_limits<double>::infinity();
    const int top = std::min(K, wall_last);
    for (int k = top - 1; k >= k0; --k) {
        if (q[k].y() < sec.inner_turning.y() - 0.05) break;  // below the ledge: the root side
        undercut = std::max(undercut, q[k].x() - min_u);
        min_u = std::min(min_u, q[k].x());
    }
    sec.undercut_mm = undercut;
    if (sec.wall_line.length_mm < 0.3) {
        char buf[64];
        std::snprintf(buf, sizeof buf, "short axial wall (%.2f mm straight); ",
                      sec.wall_line.length_mm);
        notes += buf;
    }
    sec.valid = true;
    if (!notes.empty()) notes.resize(notes.size() - 2);
    sec.note = notes;
}

}  // namespace crownprep::geo
