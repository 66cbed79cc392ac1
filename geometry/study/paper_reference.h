#pragma once
// The paper's published study figures (Liang & Yuan: Results, Tables 1–6), for setting crownprep's
// study beside them. Errors in mm, convergence in degrees (as printed).

#include <array>

namespace crownprep::geo {

struct PaperAnova {
    double ss_between, ss_within, ss_total;
    int df_between, df_within, df_total;
    double ms_between, ms_within, f, p;
    int table;  ///< the paper's table number
};

struct PaperTTest {
    double levene_f, levene_p;
    double t, df_equal, p_equal;
    double df_unequal, p_unequal;
    double mean_difference, se_difference;
    int table;
};

struct PaperParameter {
    const char* key;            ///< "occlusal_reduction_mm", "shoulder_width_mm", "convergence_deg"
    const char* name;           ///< for tables
    const char* unit;           ///< "mm" or "°"
    double mean, sd, min, max;  ///< error over the 40 preparations
    PaperAnova anova;
    PaperTTest t_test;
    int figure;
};

/// Occlusal reduction, shoulder width, convergence (the order of geo::StudyParameter).
inline const std::array<PaperParameter, 3>& paper_reference() {
    static const std::array<PaperParameter, 3> kPaper = {{
        {"occlusal_reduction_mm",
         "occlusal reduction",
         "mm",
         0.0096,
         0.0108,
         0.0001,
         0.0890,
         {0.001, 0.001, 0.001, 19, 20, 39, 0.000, 0.000, 0.644, 0.829, 1},
         {8.115, 0.007, -1.471, 38, 0.150, 28.076, 0.152, -0.0027450, 0.0018664, 2},
         10},
        {"shoulder_width_mm",
         "shoulder width",
         "mm",
         0.0006,
         0.0004,
         0.0,
         0.0017,
         {0.000, 0.000, 0.000, 19, 20, 39, 0.000, 0.000, 0.599, 0.865, 5},
         {0.390, 0.536, -0.792, 38, 0.433, 37.986, 0.433, -0.0000450, 0.0000568, 6},
         11},
        {"convergence_deg",
         "convergence angle",
         "°",
         0.1201,
         0.1288,
         0.0001,
         0.5124,
         {0.209, 0.240, 0.449, 19, 20, 39, 0.011, 0.012, 0.913, 0.577, 3},
         {0.494, 0.486, 1.971, 38, 0.056, 37.742, 0.056, 0.0645400, 0.0327417, 4},
         12},
    }};
    return kPaper;
}

}  // namespace crownprep::geo
