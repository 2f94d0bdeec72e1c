/*
 * controller.c - active flutter suppression: discrete LQR on the Kalman current estimate,
 * 32-bit fixed point with 64-bit accumulators (integer arithmetic only).
 *
 * case:              paper-thermal-30
 * design.json:       sha256 1dca2a2c3477b406ceadbe434aaccd3b048dd1e985d8ae07bdd0390ce6a5de17
 * design generator:  flutterquell 0.1.0 (design.json generator.version)
 * code generator:    flutterquell codegen 0.1.0
 * numeric type:      fixed (32-bit Q-format data, 64-bit accumulators; fq_paper_thermal_30_q)
 * Generated file: do not edit; regenerate with `flutterquell codegen DIR --type fixed --prefix fq_paper_thermal_30` (formats from signal_ranges.json).
 *
 * Multiply-adds per step: 1044 (innovation p(2n+m+1), correction 2n(p+1), command m 2n,
 * volts m, prediction 2n(2n+m)). See controller.h for the algorithm, the API and the format.
 *
 * Coefficient tables are row-scaled: row j of a table multiplies inputs of fraction bits f_l
 * by integers q_jl = round(a_jl 2^(F_j - f_l)), so every product of the row carries F_j
 * fraction bits, the 64-bit sum is exact and cannot overflow (|q_jl| <= 2^62 / (n 2^31) for
 * n terms), and the row's _SHIFT entry (F_j minus the output's fraction bits) rounds it to
 * the output format (codegen/fixed_point.py).
 */
#include "controller.h"
#include "fq_util.h"

/*
 * RC: -C (design.json active.discrete_model.C), p x 2n, row-scaled for the innovation sum
 * r = RY (y - y_offset) + RC xp + RD u_prev.
 */
static const int32_t fq_paper_thermal_30_RC[FQ_PAPER_THERMAL_30_NY][FQ_PAPER_THERMAL_30_NX] = {
    {
        -23594351, -17877329, -4151523, 5879281, -12704366, 4967870,
        5660101, -2045818, -509920, -641207, 2784310, 660358,
        1139001, 3216246, 0, 0, 0, 0,
        0, 0, 0, 0, 0, 0,
        0, 0, 0, 0
    },
    {
        -46358667, 22606832, 23176004, -13030416, -19749999, 1967833,
        -5399915, -1087310, 5861754, -3125129, -1967169, 3013947,
        2726143, 7186131, 0, 0, 0, 0,
        0, 0, 0, 0, 0, 0,
        0, 0, 0, 0
    }
};

/*
 * RD: -D (design.json active.discrete_model.D), p x m, in the innovation rows' scaling.
 */
static const int32_t fq_paper_thermal_30_RD[FQ_PAPER_THERMAL_30_NY][FQ_PAPER_THERMAL_30_NU] = {
    {
        0, 0
    },
    {
        0, 0
    }
};

/*
 * RY: the unit coefficient of (y - y_offset) in each innovation row's scaling (a power of two).
 */
static const int32_t fq_paper_thermal_30_RY[FQ_PAPER_THERMAL_30_NY] = {
    67108864, 67108864
};

/*
 * R_SHIFT: rounding shift of each innovation sum to the format of r.
 */
static const uint8_t fq_paper_thermal_30_R_SHIFT[FQ_PAPER_THERMAL_30_NY] = {
    24u, 25u
};

/*
 * ZX: the unit coefficient of xp in each correction row's scaling (a power of two).
 */
static const int32_t fq_paper_thermal_30_ZX[FQ_PAPER_THERMAL_30_NX] = {
    536870912, 536870912, 536870912, 536870912, 536870912, 536870912, 536870912, 536870912,
    536870912, 536870912, 536870912, 536870912, 536870912, 536870912, 536870912, 536870912,
    536870912, 536870912, 536870912, 536870912, 536870912, 536870912, 536870912, 536870912,
    536870912, 536870912, 536870912, 536870912
};

/*
 * M: Kalman current-estimator gain (design.json active.observer.M), 2n x p, row-scaled;
 * xh = ZX xp + M r.
 */
static const int32_t fq_paper_thermal_30_M[FQ_PAPER_THERMAL_30_NX][FQ_PAPER_THERMAL_30_NY] = {
    {
        275936103, 206275305
    },
    {
        307669859, -283008243
    },
    {
        308225705, 67396239
    },
    {
        92590019, -9298594
    },
    {
        72534898, -19629784
    },
    {
        310617102, 2160876
    },
    {
        237992447, 49134473
    },
    {
        -654141818, 306485643
    },
    {
        -269128061, 82876492
    },
    {
        -366119223, 6882483
    },
    {
        612060442, -250757729
    },
    {
        -37437626, 277992522
    },
    {
        397987552, -100336527
    },
    {
        201681260, 202384141
    },
    {
        288571484, 407060618
    },
    {
        319884342, -74415469
    },
    {
        -155883403, -196867372
    },
    {
        -389550336, 343321211
    },
    {
        232265822, 110921887
    },
    {
        -399392243, 131576962
    },
    {
        -366001351, 216549643
    },
    {
        267859406, 21243373
    },
    {
        1678840, -318863697
    },
    {
        289196718, 259589199
    },
    {
        -71034966, 77645543
    },
    {
        -225293172, -315343330
    },
    {
        10376572, -458446802
    },
    {
        -28430011, -222049084
    }
};

/*
 * Z_SHIFT: rounding shift of each correction sum to the format of xh.
 */
static const uint8_t fq_paper_thermal_30_Z_SHIFT[FQ_PAPER_THERMAL_30_NX] = {
    29u, 29u, 29u, 29u, 29u, 29u, 29u, 29u, 29u, 29u, 29u, 30u, 29u, 29u, 29u, 29u,
    29u, 29u, 28u, 29u, 29u, 29u, 29u, 29u, 28u, 29u, 29u, 29u
};

/*
 * NK: -K, the discrete LQR gain (design.json active.lqr.K), m x 2n, row-scaled; u = NK xh.
 */
static const int32_t fq_paper_thermal_30_NK[FQ_PAPER_THERMAL_30_NU][FQ_PAPER_THERMAL_30_NX] = {
    {
        -37994106, 47355563, -10598024, 43584349, 22098542, 4972767,
        3885383, -4677705, -2225274, 4387083, -8314871, -14031545,
        -17432070, -8328400, -50558586, 11101193, 2215916, -32412994,
        26751909, 36200186, 32956285, -3289916, -23339852, 21972216,
        -21395679, -21434758, 940377, -40388734
    },
    {
        11448109, 3238962, 4882560, 2112165, -12539749, 2057387,
        -3806318, 4267808, 2876473, 7269939, 5699889, 4498725,
        8929219, -4832029, -16691411, 62953472, 6198640, 9079023,
        -18057710, 12459807, -11405965, 9663380, 1737883, 10603142,
        2389705, 5400207, 1315796, -6493392
    }
};

/*
 * K_SHIFT: rounding shift of each command sum to the format of u.
 */
static const uint8_t fq_paper_thermal_30_K_SHIFT[FQ_PAPER_THERMAL_30_NU] = {
    24u, 22u
};

/*
 * VQ: V_max per patch (design.json active.V_max) scaled for volts = VQ u.
 */
static const int32_t fq_paper_thermal_30_VQ[FQ_PAPER_THERMAL_30_NU] = {
    2097152000, 2097152000
};

/*
 * V_SHIFT: rounding shift of each volts product to the format of volts.
 */
static const uint8_t fq_paper_thermal_30_V_SHIFT[FQ_PAPER_THERMAL_30_NU] = {
    30u, 30u
};

/*
 * AB: [Ad | Bd] (design.json active.discrete_model.A, B), 2n x (2n+m), row-scaled;
 * xp = AB [xh; u]; state [q, dq/dt] modal, mass-normalised.
 */
static const int32_t fq_paper_thermal_30_AB[FQ_PAPER_THERMAL_30_NX][FQ_PAPER_THERMAL_30_NX + FQ_PAPER_THERMAL_30_NU] = {
    {
        67090559, -71821, -15400, 10888, -21057, 12740,
        -13197, 2334, 814, -8613, -170, 463,
        1519, -6148, 3431240, -5785, -611, 964,
        -1024, -1177, -763, 172, 101, -1526,
        131, 98, 151, -1081, 9925, 5907
    },
    {
        189150, 66917700, -15367, 149027, -173500, 58781,
        4566, -14296, -517, -18773, -25122, -8821,
        2320, -36851, 2342, 13710057, 567, 6216,
        -7529, 4282, -3007, -34, -191, -3761,
        -1335, -1018, 420, -5787, 12659, -30907
    },
    {
        45538, -23001, 66903540, -139751, -162970, -6122,
        23829, 9915, -5031, -8932, 7834, -733,
        -24918, -14664, 606, 612, 6850371, -4782,
        -6176, -404, 1480, 1886, 2543, -1566,
        616, 223, -1723, -2217, 3331, -7071
    },
    {
        -9218, -154123, 117627, 66241352, -10580, -76,
        86645, 74819, -17476, 27813, -1953, 12677,
        -17083, 19190, 1023, -8278, 4004, 6828153,
        -2346, -106, 6121, 11131, -2820, 5043,
        1138, 359, -1113, 3074, 38809, -25980
    },
    {
        -7081, 152670, 146887, -4728, 66072913, 384,
        71477, 17962, -16911, -81190, 14835, 9122,
        6706, -34280, -728, 7233, 4407, -2144,
        6824239, 144, 5104, 2120, -2618, -13477,
        205, -850, -353, -5747, -38834, 50359
    },
    {
        167370, -73698, 18247, -28158, -1929, 65857594,
        -140158, 88204, 14856, -12763, -18423, -1192,
        -16864, -1145, -5298, -3959, 654, -1167,
        172, 13628041, -9475, 12520, 1891, -572,
        -1167, -850, -1305, 511, -132224, -74365
    },
    {
        196257, 41509, 37871, -363134, -240921, 97306,
        64941547, 16910, 16705, -8041, -163791, -97370,
        66562, -34146, 3902, -10354, 999, -12041,
        -7812, 6778, 13565597, 1931, 3095, 1522,
        -11273, -14587, 4751, -4580, -42592, 78685
    },
    {
        -143632, -14637, 52084, -1079700, -149789, -351139,
        49223, 64500567, -9043, 23491, 77830, -154781,
        473471, 39262, -3620, 14243, 3881, -33406,
        -6485, -23166, 2597, 27068002, -504, 3118,
        6121, -24717, 33679, 3174, 39336, -163538
    },
    {
        -95067, 2510, -56686, 68266, 57069, -16901,
        125439, 10197, 64095792, -14891, -47845, 224592,
        73456, 15944, -1705, -785, 10866, 637,
        752, -1447, 10206, 2134, 27021644, -3420,
        -3451, 32740, 4706, 1958, 24964, -23190
    },
    {
        537919, 238273, 15630, -470156, 1395266, -52387,
        15980, 23591, -5577, 63876579, 137359, 94455,
        56745, -492931, 6462, 6864, -827, -11214,
        38453, -1250, 6319, 3130, -2139, 26997363,
        10264, 14120, 5452, -77703, -114143, -190111
    },
    {
        -266055, 257541, -71199, 89391, -2260, -40283,
        616104, -25594, -22953, -140804, 62828560, -4854,
        -75940, 15147, -2301, 23730, -1822, 13128,
        -6497, -2378, 42193, -1978, -3485, -17708,
        13420741, -3901, -5883, 6933, 223548, -177873
    },
    {
        -40848, 90099, 43375, 51342, -1391, -22518,
        330578, 128203, -132704, -72215, -45033, 61868527,
        12771, 25483, -429, 7691, 2752, -3682,
        -8342, -2900, 20336, 14221, -16435, -8821,
        -4712, 26711809, 2441, 6463, 40909, -71921
    },
    {
        -106870, -1350, 294406, -60774, -53944, -53219,
        -230962, -456312, -42352, -87697, -27828, -35930,
        61576456, 31662, -1090, 3994, 9997, -1619,
        -8256, -4236, -15176, -60558, -6519, -9001,
        -2565, -1835, 13332979, 4298, 71720, -139016
    },
    {
        27480, 379062, 140354, -102101, 60396, -10997,
        10816, -24598, -8088, 419055, -3374, 5286,
        -31648, 59603135, -1369, 20460, 4046, -1813,
        -1960, 558, 996, -5594, -1353, 48247,
        2160, 3647, -2226, 26408609, 71963, 55615
    },
    {
        -717261, -2803865, -601078, 423110, -819029, 497716,
        -512688, 90768, 31532, -332913, -6943, 17821,
        58181, -233574, 66917917, -321482, -34107, 44817,
        -53914, -28936, -47273, 12886, 6112, -82287,
        4884, 5041, 7901, -58199, 387857, 230710
    },
    {
        1845210, -1867499, -150345, 1451002, -1688385, 571681,
        45318, -138856, -4892, -181071, -242925, -85013,
        21767, -351458, 38607, 66714916, 2962, 85406,
        -102271, 61286, -27764, -9828, -2203, -49051,
        -21323, -15744, 4848, -80538, 123599, -301863
    },
    {
        888147, -449304, -4007902, -2720798, -3171294, -119081,
        461935, 191733, -99405, -172344, 150714, -14774,
        -478805, -279851, 19414, -3423, 66619414, -139744,
        -174642, -11948, 44659, 49883, 42768, -42327,
        17162, 3359, -50001, -62435, 65098, -138035
    },
    {
        -179268, -2999960, 2289733, -16903657, -202674, -2827,
        1678706, 1447596, -337445, 537044, -40192, 244308,
        -326251, 365154, 18383, -264119, 117210, 65965725,
        -49163, -2150, 176818, 316089, -78069, 135083,
        20779, 23807, -32889, 85002, 755788, -506445
    },
    {
        -138289, 2969896, 2857935, -90120, -20178619, 8000,
        1383824, 347442, -326414, -1567054, 286158, 176666,
        131112, -650887, -15346, 242823, 134818, -43272,
        65833324, 3071, 146827, 65158, -73360, -370044,
        13848, -4377, -2363, -156712, -755771, 981142
    },
    {
        1627021, -716570, 177277, -274647, -18257, -12173471,
        -1356121, 852365, 143445, -123359, -176611, -10935,
        -160671, -11197, -37521, -63063, 9415, -16066,
        1368, 65562854, -138797, 180412, 28267, -14078,
        -17438, -9025, -18235, 4184, -1286228, -723824
    },
    {
        1905784, 401596, 366081, -3518203, -2332141, 941314,
        -21040199, 161685, 161253, -77985, -1572261, -931721,
        637214, -325158, 54296, -86560, 16025, -177635,
        -116048, 98286, 64650574, 29943, 41181, 9368,
        -163813, -206036, 68172, -67033, -414726, 764061
    },
    {
        -696945, -68932, 252067, -5223297, -724130, -1696992,
        235455, -12647273, -43439, 112429, 372645, -739529,
        2261828, 187407, -23553, 66588, 23168, -252332,
        -43983, -171045, 20764, 64196906, -5458, 22921,
        42579, -171085, 241743, 28414, 191381, -793108
    },
    {
        -460185, 12396, -274349, 329196, 274731, -81545,
        604261, 48986, -14591880, -71410, -229513, 1072163,
        351099, 75969, -12244, -3380, 47821, 8782,
        8389, -9839, 70386, 13727, 63837274, -21514,
        -24693, 233130, 35005, 14781, 120941, -112348
    },
    {
        2603159, 1153663, 76510, -2271209, 6737098, -253033,
        77463, 113204, -26892, -15650127, 657166, 450502,
        270192, -2335783, 53900, 73299, -2675, -93765,
        303209, -14867, 33241, 23031, -12216, 63646197,
        72512, 99665, 35778, -539023, -553123, -920221
    },
    {
        -2565402, 2483649, -686662, 854620, -27740, -385389,
        5915167, -244610, -219394, -1347693, -41322086, -45980,
        -721225, 139947, -44622, 315697, -29584, 141611,
        -63100, -36438, 614117, -36224, -48990, -265289,
        62542921, -40863, -82064, 76757, 2158132, -1715295
    },
    {
        -196014, 433329, 208788, 245139, -7319, -107839,
        1582605, 613394, -634210, -344578, -214198, -25232225,
        60339, 119245, -3785, 52239, 16893, -13387,
        -40251, -17746, 153558, 111623, -123763, -66729,
        -30218, 61596668, 13873, 39527, 196933, -346003
    },
    {
        -1028019, -14035, 2829755, -569855, -515264, -506732,
        -2211594, -4362005, -403928, -837356, -264229, -341179,
        -53236569, 299331, -19514, 37859, 145941, -25710,
        -88431, -58630, -223923, -890025, -91181, -145697,
        -34000, -41726, 61278277, 62549, 690213, -1335751
    },
    {
        134984, 1815047, 671278, -489345, 294981, -52514,
        51751, -116378, -38398, 1990728, -16722, 24454,
        -149232, -35931142, -5371, 162495, 31306, -17357,
        -4196, 811, 6616, -35059, -9212, 372924,
        9738, 19197, -15976, 59381593, 343975, 265283
    }
};

/*
 * AB_SHIFT: rounding shift of each prediction sum to the format of xp.
 */
static const uint8_t fq_paper_thermal_30_AB_SHIFT[FQ_PAPER_THERMAL_30_NX] = {
    26u, 26u, 26u, 26u, 26u, 26u, 26u, 26u, 26u, 26u, 26u, 25u, 26u, 26u, 26u, 26u,
    26u, 26u, 27u, 26u, 26u, 26u, 26u, 26u, 27u, 26u, 26u, 26u
};

/*
 * y_offset: sensor readings at the linearisation point (design.json active.observer.y_offset,
 * zeros when absent), in the readings' formats; subtracted from every reading.
 */
static const int32_t fq_paper_thermal_30_y_offset[FQ_PAPER_THERMAL_30_NY] = {
    -139447324, -117161584
};

/*
 * u_max: command limit (design.json active.u_max) in each command's format, rounded toward zero.
 */
static const int32_t fq_paper_thermal_30_u_max[FQ_PAPER_THERMAL_30_NU] = {
    1073741824, 1073741824
};

void fq_paper_thermal_30_init(fq_paper_thermal_30_state *s)
{
    fq_paper_thermal_30_reset(s);
}

void fq_paper_thermal_30_reset(fq_paper_thermal_30_state *s)
{
    uint32_t j;
    for (j = 0u; j < FQ_PAPER_THERMAL_30_NX; j++) {
        s->xp[j] = 0;
    }
    for (j = 0u; j < FQ_PAPER_THERMAL_30_NU; j++) {
        s->u_prev[j] = 0;
    }
    s->fault = 0u;
}

void fq_paper_thermal_30_step(fq_paper_thermal_30_state *s, const fq_paper_thermal_30_inputs *in, fq_paper_thermal_30_outputs *out)
{
    uint8_t bad = 0u;
    uint32_t i;
    uint32_t j;

    for (i = 0u; i < FQ_PAPER_THERMAL_30_NY; i++) {
        if (in->y[i] == FQ_PAPER_THERMAL_30_Q_INVALID) {
            bad = 1u;
        }
    }
    out->input_fault = bad;
    if (bad != 0u) {
        /* invalid reading: zero command, latch the fault, restart the estimate */
        s->fault = 1u;
        for (j = 0u; j < FQ_PAPER_THERMAL_30_NX; j++) {
            s->xp[j] = 0;
        }
        for (i = 0u; i < FQ_PAPER_THERMAL_30_NU; i++) {
            s->u_prev[i] = 0;
            out->u[i] = 0;
            out->volts[i] = 0;
        }
    } else {
        fq_paper_thermal_30_q r[FQ_PAPER_THERMAL_30_NY];            /* innovation */
        fq_paper_thermal_30_q z[FQ_PAPER_THERMAL_30_NX + FQ_PAPER_THERMAL_30_NU]; /* [xh; u]: corrected estimate, then the command */
        /* correct: r = (y - y_offset) - C xp - D u_prev (RC = -C, RD = -D);  xh = xp + M r */
        for (i = 0u; i < FQ_PAPER_THERMAL_30_NY; i++) {
            const fq_paper_thermal_30_q d = fq_sat_q((int64_t)in->y[i] - (int64_t)fq_paper_thermal_30_y_offset[i], INT32_MAX);
            const int64_t acc = (fq_dot_q(fq_paper_thermal_30_RC[i], s->xp, FQ_PAPER_THERMAL_30_NX)
                                 + fq_dot_q(fq_paper_thermal_30_RD[i], s->u_prev, FQ_PAPER_THERMAL_30_NU))
                                + ((int64_t)fq_paper_thermal_30_RY[i] * (int64_t)d);
            r[i] = fq_sat_q(fq_rshift_q(acc, fq_paper_thermal_30_R_SHIFT[i]), INT32_MAX);
        }
        for (j = 0u; j < FQ_PAPER_THERMAL_30_NX; j++) {
            const int64_t acc = ((int64_t)fq_paper_thermal_30_ZX[j] * (int64_t)s->xp[j])
                                + fq_dot_q(fq_paper_thermal_30_M[j], r, FQ_PAPER_THERMAL_30_NY);
            z[j] = fq_sat_q(fq_rshift_q(acc, fq_paper_thermal_30_Z_SHIFT[j]), INT32_MAX);
        }
        /* command: u = sat(-K xh) (NK = -K); the new u is also the held command of the next sample */
        for (i = 0u; i < FQ_PAPER_THERMAL_30_NU; i++) {
            const fq_paper_thermal_30_q u = fq_sat_q(fq_rshift_q(fq_dot_q(fq_paper_thermal_30_NK[i], z, FQ_PAPER_THERMAL_30_NX),
                                                   fq_paper_thermal_30_K_SHIFT[i]), fq_paper_thermal_30_u_max[i]);
            z[FQ_PAPER_THERMAL_30_NX + i] = u;
            s->u_prev[i] = u;
            out->u[i] = u;
            out->volts[i] = fq_sat_q(fq_rshift_q((int64_t)fq_paper_thermal_30_VQ[i] * (int64_t)u, fq_paper_thermal_30_V_SHIFT[i]),
                                     INT32_MAX);
        }
        /* predict: xp = A xh + B u = [A B] [xh; u] */
        for (j = 0u; j < FQ_PAPER_THERMAL_30_NX; j++) {
            s->xp[j] = fq_sat_q(fq_rshift_q(fq_dot_q(fq_paper_thermal_30_AB[j], z, FQ_PAPER_THERMAL_30_NX + FQ_PAPER_THERMAL_30_NU),
                                            fq_paper_thermal_30_AB_SHIFT[j]), INT32_MAX);
        }
    }
    out->fault = s->fault;
}
