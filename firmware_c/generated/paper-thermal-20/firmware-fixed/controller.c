/*
 * controller.c - active flutter suppression: discrete LQR on the Kalman current estimate,
 * 32-bit fixed point with 64-bit accumulators (integer arithmetic only).
 *
 * case:              paper-thermal-20
 * design.json:       sha256 aafec4ea14ed028e4a4924aa0fc8a76e76da74881ca9779d0dc6e639914fbac8
 * design generator:  flutterquell 0.1.0 (design.json generator.version)
 * code generator:    flutterquell codegen 0.1.0
 * numeric type:      fixed (32-bit Q-format data, 64-bit accumulators; fq_paper_thermal_20_q)
 * Generated file: do not edit; regenerate with `flutterquell codegen DIR --type fixed --prefix fq_paper_thermal_20` (formats from signal_ranges.json).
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
static const int32_t fq_paper_thermal_20_RC[FQ_PAPER_THERMAL_20_NY][FQ_PAPER_THERMAL_20_NX] = {
    {
        -47188702, -35754657, -8303045, 11758561, -25408731, 9935740,
        11320202, -4091636, -1019840, -1282414, 5568621, 1320716,
        2278002, 6432492, 0, 0, 0, 0,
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
static const int32_t fq_paper_thermal_20_RD[FQ_PAPER_THERMAL_20_NY][FQ_PAPER_THERMAL_20_NU] = {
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
static const int32_t fq_paper_thermal_20_RY[FQ_PAPER_THERMAL_20_NY] = {
    67108864, 67108864
};

/*
 * R_SHIFT: rounding shift of each innovation sum to the format of r.
 */
static const uint8_t fq_paper_thermal_20_R_SHIFT[FQ_PAPER_THERMAL_20_NY] = {
    25u, 25u
};

/*
 * ZX: the unit coefficient of xp in each correction row's scaling (a power of two).
 */
static const int32_t fq_paper_thermal_20_ZX[FQ_PAPER_THERMAL_20_NX] = {
    536870912, 536870912, 536870912, 536870912, 536870912, 536870912, 536870912, 536870912,
    536870912, 536870912, 536870912, 536870912, 536870912, 536870912, 536870912, 536870912,
    536870912, 536870912, 536870912, 536870912, 536870912, 536870912, 536870912, 536870912,
    536870912, 536870912, 536870912, 536870912
};

/*
 * M: Kalman current-estimator gain (design.json active.observer.M), 2n x p, row-scaled;
 * xh = ZX xp + M r.
 */
static const int32_t fq_paper_thermal_20_M[FQ_PAPER_THERMAL_20_NX][FQ_PAPER_THERMAL_20_NY] = {
    {
        253580444, 202097268
    },
    {
        318500701, -269986144
    },
    {
        249770239, 53452757
    },
    {
        70366117, -5013550
    },
    {
        79112825, -19236170
    },
    {
        268611067, 13390159
    },
    {
        224805397, 48878515
    },
    {
        -621663845, 298273341
    },
    {
        -261900357, 86198377
    },
    {
        -330326961, 10709097
    },
    {
        612155723, -245124569
    },
    {
        -45199700, 241155545
    },
    {
        395607792, -91487630
    },
    {
        209593113, 198046905
    },
    {
        263517314, 397923472
    },
    {
        611008196, -133359154
    },
    {
        -162825079, -220091078
    },
    {
        -398546757, 336221405
    },
    {
        463593183, 222435304
    },
    {
        -418395322, 125329626
    },
    {
        -365363567, 224905242
    },
    {
        287780979, 25212939
    },
    {
        14762281, -327598312
    },
    {
        292374530, 263282317
    },
    {
        -195679794, 137887313
    },
    {
        -229217034, -314996787
    },
    {
        -43025572, -463878287
    },
    {
        -21723618, -208394081
    }
};

/*
 * Z_SHIFT: rounding shift of each correction sum to the format of xh.
 */
static const uint8_t fq_paper_thermal_20_Z_SHIFT[FQ_PAPER_THERMAL_20_NX] = {
    29u, 29u, 29u, 29u, 29u, 29u, 29u, 29u, 29u, 29u, 29u, 30u, 28u, 29u, 29u, 29u,
    29u, 29u, 29u, 29u, 29u, 28u, 29u, 29u, 29u, 29u, 29u, 29u
};

/*
 * NK: -K, the discrete LQR gain (design.json active.lqr.K), m x 2n, row-scaled; u = NK xh.
 */
static const int32_t fq_paper_thermal_20_NK[FQ_PAPER_THERMAL_20_NU][FQ_PAPER_THERMAL_20_NX] = {
    {
        -41365639, 50076775, -7358104, 44572255, 17607736, 5881724,
        1266032, -4223532, -2244371, 4600062, -6986739, -13558139,
        -8605833, -8631812, -60492555, 12691274, -1970658, -29359886,
        26899634, 36037592, 32082006, -2354943, -23663052, 22523617,
        -21535669, -20289868, -276571, -39723964
    },
    {
        24694665, 4820832, 10878015, 1538072, -22454350, 3276687,
        -5850963, 8350463, 5522288, 14721932, 10658153, 8909419,
        8872898, -9559050, -35157500, 60605551, 15168388, 15444865,
        -35083843, 23916681, -23012703, 9976439, 4924677, 21335507,
        4820702, 11093459, 2913162, -12750779
    }
};

/*
 * K_SHIFT: rounding shift of each command sum to the format of u.
 */
static const uint8_t fq_paper_thermal_20_K_SHIFT[FQ_PAPER_THERMAL_20_NU] = {
    24u, 23u
};

/*
 * VQ: V_max per patch (design.json active.V_max) scaled for volts = VQ u.
 */
static const int32_t fq_paper_thermal_20_VQ[FQ_PAPER_THERMAL_20_NU] = {
    2097152000, 2097152000
};

/*
 * V_SHIFT: rounding shift of each volts product to the format of volts.
 */
static const uint8_t fq_paper_thermal_20_V_SHIFT[FQ_PAPER_THERMAL_20_NU] = {
    30u, 30u
};

/*
 * AB: [Ad | Bd] (design.json active.discrete_model.A, B), 2n x (2n+m), row-scaled;
 * xp = AB [xh; u]; state [q, dq/dt] modal, mass-normalised.
 */
static const int32_t fq_paper_thermal_20_AB[FQ_PAPER_THERMAL_20_NX][FQ_PAPER_THERMAL_20_NX + FQ_PAPER_THERMAL_20_NU] = {
    {
        67090505, -61688, -13898, 7248, -13208, 7811,
        -12957, 2485, 984, -7613, 254, 435,
        703, -4369, 3431239, -2547, -560, 839,
        -755, -1514, -747, 96, 125, -1389,
        160, 94, 144, -836, 8735, 5230
    },
    {
        229597, 66914079, -8234, 136659, -149641, 45435,
        2189, -10656, -43, -14104, -24697, -8283,
        263, -30568, 3033, 6854905, 810, 5794,
        -6714, 3371, -3170, 232, -126, -3122,
        -1306, -944, 297, -4922, 9019, -32196
    },
    {
        51531, -15873, 66861852, -129640, -150859, -5361,
        15864, 6459, -3597, -6348, 6645, -2602,
        -11308, -12405, 708, 549, 6848949, -4438,
        -5763, -352, 935, 706, 2739, -1212,
        534, -34, -1565, -1906, 2996, -7098
    },
    {
        -23797, -166437, 127648, 66197314, -14245, 1454,
        83866, 68904, -13105, 24097, -1987, 9111,
        -5486, 13361, 774, -4560, 4347, 6826648,
        -2471, -2, 5932, 5162, -2222, 4534,
        1136, -130, -693, 2272, 39137, -25085
    },
    {
        24353, 176477, 158912, -8366, 66037016, -3358,
        65771, 16066, -12586, -74102, 10873, 5975,
        3088, -22807, -191, 4430, 4818, -2268,
        6823011, -112, 4714, 930, -2026, -12508,
        -66, -1283, -390, -4167, -39997, 48797
    },
    {
        88386, -126962, 21282, -22109, -16878, 65802967,
        -123410, 84555, 11732, -10732, -12144, -326,
        -5431, -921, -6645, -3800, 757, -960,
        -339, 13624306, -8329, 6011, 1463, -294,
        -736, -731, -893, 542, -127254, -73953
    },
    {
        199930, 31931, 6016, -373978, -263488, 113977,
        64871449, 13495, 8641, -6338, -154058, -87688,
        30182, -23746, 3965, -5504, -90, -12414,
        -8586, 7920, 13560795, 731, 1989, 1755,
        -10607, -13257, 4327, -3147, -41347, 78086
    },
    {
        -133619, 43682, -3243, -1173299, -179932, -365464,
        35455, 64428389, -19381, 20488, 57166, -137321,
        223043, 43060, -3450, 9114, 1989, -36618,
        -7518, -24151, 1655, 13529051, -1924, 2705,
        4701, -22318, 31801, 3699, 36955, -164008
    },
    {
        -84164, 10124, -33589, 138120, 126149, -29354,
        93228, -151, 63986936, -9102, -25444, 186064,
        33585, 13481, -1518, -132, 11653, 3031,
        3119, -2301, 7997, 357, 27006700, -2625,
        -1913, 27442, 4275, 1619, 24173, -23344
    },
    {
        602003, 313091, 56997, -529177, 1507503, -44254,
        22665, 20545, 232, 63810746, 125909, 81102,
        25014, -412053, 7558, 5992, 589, -13239,
        42308, -693, 6779, 1356, -1342, 26988318,
        9479, 12284, 4990, -66552, -117989, -194397
    },
    {
        -238803, 263969, -90309, 88966, -65763, -15085,
        654440, -46238, -606, -152127, 62722409, 5107,
        -29483, 7112, -1835, 12086, -2475, 13111,
        -8672, -651, 44834, -2407, -413, -19269,
        13413436, -2529, -4714, 5823, 225553, -174115
    },
    {
        -42644, 98613, 13253, -5960, -52060, -19027,
        369009, 145549, -171070, -85504, -35089, 61771071,
        1986, 18129, -460, 4138, 1719, -5645,
        -10078, -2660, 22981, 8305, -21719, -10652,
        -4027, 26698369, 1835, 5446, 41138, -70740
    },
    {
        -228491, -60664, 662314, 74654, -124682, -58324,
        -510849, -966459, -97056, -188736, -21684, -89413,
        61467009, 29473, -2432, 2009, 22516, 3493,
        -17087, -5169, -33724, -64275, -14741, -19842,
        -2790, -6095, 26650855, 3918, 146466, -274986
    },
    {
        142069, 480065, 176640, -195725, 244611, -10081,
        52394, -20759, -10519, 499658, -11407, -2076,
        -24259, 59569428, 598, 13698, 5292, -5031,
        4373, 621, 3860, -2533, -1689, 59374,
        1605, 2629, -3393, 26403937, 68443, 53767
    },
    {
        -719599, -2408207, -542397, 281456, -513714, 306053,
        -503165, 96519, 38082, -294231, 9440, 16730,
        26915, -165733, 66917867, -140501, -31105, 37548,
        -38241, -48622, -46319, 7047, 7468, -74304,
        6578, 4815, 7445, -43992, 341451, 204360
    },
    {
        4478685, -3805850, -161531, 2660831, -2912132, 883521,
        44715, -207218, -629, -271903, -477361, -159625,
        4602, -582992, 97425, 66711292, 13046, 158464,
        -180718, 95916, -60270, -2563, -2509, -79465,
        -41797, -29344, 6112, -135983, 176245, -628779
    },
    {
        1004836, -310381, -4820749, -2523161, -2934933, -104241,
        307348, 124747, -71771, -122384, 127813, -50569,
        -217252, -236701, 22407, 5404, 66577786, -129649,
        -162549, -10428, 28753, 18039, 48481, -32009,
        14789, -4105, -45407, -53409, 58554, -138552
    },
    {
        -463428, -3239072, 2483883, -17759552, -273969, 27059,
        1624292, 1332562, -252902, 465018, -41005, 175948,
        -104545, 253992, 11098, -144362, 127220, 65921744,
        -52809, 907, 171270, 146233, -60604, 120241,
        20703, 9574, -20688, 61714, 762103, -488955
    },
    {
        474016, 3432623, 3090979, -160380, -20875943, -64612,
        1272724, 310659, -242796, -1429588, 209942, 116483,
        60459, -432186, 355, 145193, 146832, -46893,
        65797459, -4405, 135429, 28795, -56083, -341736,
        5943, -16930, -3417, -110881, -778330, 950642
    },
    {
        858309, -1234045, 206733, -216290, -163099, -12703219,
        -1193685, 816793, 113232, -103721, -116261, -2652,
        -51571, -9078, -57224, -58140, 10926, -13046,
        -6098, 65508315, -122066, 86559, 22028, -10014,
        -11169, -7294, -12242, 4634, -1237692, -719718
    },
    {
        1940539, 308518, 56964, -3621655, -2549410, 1102201,
        -21716780, 128845, 83447, -61466, -1478107, -838657,
        288751, -226096, 55206, -48043, 116, -183045,
        -127324, 114931, 64580579, 11560, 25068, 12761,
        -154093, -186694, 61985, -46253, -402546, 758051
    },
    {
        -1295093, 427720, -32329, -11347002, -1738725, -3530900,
        337394, -25989564, -186227, 196134, 546999, -1311469,
        2129882, 410777, -44606, 95684, 18703, -551421,
        -102999, -356397, 27767, 64124835, -31572, 39829,
        64518, -307279, 456142, 64420, 359448, -1590325
    },
    {
        -407291, 49278, -162552, 666668, 608205, -141541,
        449128, -760, -15114922, -43653, -122008, 887676,
        160381, 64166, -10879, 216, 53551, 26233,
        25641, -16054, 54303, 1699, 63728558, -15734,
        -13506, 194645, 31865, 12318, 117143, -113063
    },
    {
        2913255, 1515909, 276670, -2555226, 7275794, -213716,
        109233, 98446, 1076, -15966148, 602067, 386623,
        119024, -1951269, 61897, 55329, 7654, -108509,
        331246, -10809, 36565, 9994, -6410, 63580409,
        66796, 86333, 32420, -458230, -571707, -940661
    },
    {
        -2301587, 2543957, -871441, 850267, -639770, -142435,
        6280149, -442484, -5439, -1455416, -42335312, 49141,
        -279783, 63871, -37829, 161032, -39113, 141343,
        -94782, -11285, 652395, -38727, -4354, -287897,
        62436925, -20941, -65111, 60693, 2176898, -1678559
    },
    {
        -204590, 474134, 63306, -30641, -251070, -90994,
        1765806, 696071, -817118, -407837, -166833, -25694990,
        9289, 84534, -4010, 28243, 9361, -27673,
        -52875, -15999, 172745, 64474, -162083, -79998,
        -25251, 61499346, 9478, 32179, 197987, -340215
    },
    {
        -1099175, -294060, 3182779, 373928, -595160, -275663,
        -2444132, -4616830, -462441, -900718, -102313, -424333,
        -27137096, 139473, -21357, 4455, 164285, 23272,
        -92591, -34608, -248347, -471890, -103511, -159024,
        -17031, -59278, 61168997, 28750, 704685, -1320784
    },
    {
        685050, 2299221, 845107, -937360, 1175994, -48081,
        249655, -98006, -49878, 2372532, -54747, -10346,
        -114304, -36089402, 8928, 106448, 40361, -40727,
        41792, 1268, 27378, -15612, -11639, 453423,
        5722, 11837, -24397, 59347897, 326767, 256386
    }
};

/*
 * AB_SHIFT: rounding shift of each prediction sum to the format of xp.
 */
static const uint8_t fq_paper_thermal_20_AB_SHIFT[FQ_PAPER_THERMAL_20_NX] = {
    26u, 26u, 26u, 26u, 26u, 26u, 26u, 26u, 26u, 26u, 26u, 25u, 27u, 26u, 26u, 26u,
    26u, 26u, 26u, 26u, 26u, 27u, 26u, 26u, 26u, 26u, 26u, 26u
};

/*
 * y_offset: sensor readings at the linearisation point (design.json active.observer.y_offset,
 * zeros when absent), in the readings' formats; subtracted from every reading.
 */
static const int32_t fq_paper_thermal_20_y_offset[FQ_PAPER_THERMAL_20_NY] = {
    -162477179, -77359205
};

/*
 * u_max: command limit (design.json active.u_max) in each command's format, rounded toward zero.
 */
static const int32_t fq_paper_thermal_20_u_max[FQ_PAPER_THERMAL_20_NU] = {
    1073741824, 1073741824
};

void fq_paper_thermal_20_init(fq_paper_thermal_20_state *s)
{
    fq_paper_thermal_20_reset(s);
}

void fq_paper_thermal_20_reset(fq_paper_thermal_20_state *s)
{
    uint32_t j;
    for (j = 0u; j < FQ_PAPER_THERMAL_20_NX; j++) {
        s->xp[j] = 0;
    }
    for (j = 0u; j < FQ_PAPER_THERMAL_20_NU; j++) {
        s->u_prev[j] = 0;
    }
    s->fault = 0u;
}

void fq_paper_thermal_20_step(fq_paper_thermal_20_state *s, const fq_paper_thermal_20_inputs *in, fq_paper_thermal_20_outputs *out)
{
    uint8_t bad = 0u;
    uint32_t i;
    uint32_t j;

    for (i = 0u; i < FQ_PAPER_THERMAL_20_NY; i++) {
        if (in->y[i] == FQ_PAPER_THERMAL_20_Q_INVALID) {
            bad = 1u;
        }
    }
    out->input_fault = bad;
    if (bad != 0u) {
        /* invalid reading: zero command, latch the fault, restart the estimate */
        s->fault = 1u;
        for (j = 0u; j < FQ_PAPER_THERMAL_20_NX; j++) {
            s->xp[j] = 0;
        }
        for (i = 0u; i < FQ_PAPER_THERMAL_20_NU; i++) {
            s->u_prev[i] = 0;
            out->u[i] = 0;
            out->volts[i] = 0;
        }
    } else {
        fq_paper_thermal_20_q r[FQ_PAPER_THERMAL_20_NY];            /* innovation */
        fq_paper_thermal_20_q z[FQ_PAPER_THERMAL_20_NX + FQ_PAPER_THERMAL_20_NU]; /* [xh; u]: corrected estimate, then the command */
        /* correct: r = (y - y_offset) - C xp - D u_prev (RC = -C, RD = -D);  xh = xp + M r */
        for (i = 0u; i < FQ_PAPER_THERMAL_20_NY; i++) {
            const fq_paper_thermal_20_q d = fq_sat_q((int64_t)in->y[i] - (int64_t)fq_paper_thermal_20_y_offset[i], INT32_MAX);
            const int64_t acc = (fq_dot_q(fq_paper_thermal_20_RC[i], s->xp, FQ_PAPER_THERMAL_20_NX)
                                 + fq_dot_q(fq_paper_thermal_20_RD[i], s->u_prev, FQ_PAPER_THERMAL_20_NU))
                                + ((int64_t)fq_paper_thermal_20_RY[i] * (int64_t)d);
            r[i] = fq_sat_q(fq_rshift_q(acc, fq_paper_thermal_20_R_SHIFT[i]), INT32_MAX);
        }
        for (j = 0u; j < FQ_PAPER_THERMAL_20_NX; j++) {
            const int64_t acc = ((int64_t)fq_paper_thermal_20_ZX[j] * (int64_t)s->xp[j])
                                + fq_dot_q(fq_paper_thermal_20_M[j], r, FQ_PAPER_THERMAL_20_NY);
            z[j] = fq_sat_q(fq_rshift_q(acc, fq_paper_thermal_20_Z_SHIFT[j]), INT32_MAX);
        }
        /* command: u = sat(-K xh) (NK = -K); the new u is also the held command of the next sample */
        for (i = 0u; i < FQ_PAPER_THERMAL_20_NU; i++) {
            const fq_paper_thermal_20_q u = fq_sat_q(fq_rshift_q(fq_dot_q(fq_paper_thermal_20_NK[i], z, FQ_PAPER_THERMAL_20_NX),
                                                   fq_paper_thermal_20_K_SHIFT[i]), fq_paper_thermal_20_u_max[i]);
            z[FQ_PAPER_THERMAL_20_NX + i] = u;
            s->u_prev[i] = u;
            out->u[i] = u;
            out->volts[i] = fq_sat_q(fq_rshift_q((int64_t)fq_paper_thermal_20_VQ[i] * (int64_t)u, fq_paper_thermal_20_V_SHIFT[i]),
                                     INT32_MAX);
        }
        /* predict: xp = A xh + B u = [A B] [xh; u] */
        for (j = 0u; j < FQ_PAPER_THERMAL_20_NX; j++) {
            s->xp[j] = fq_sat_q(fq_rshift_q(fq_dot_q(fq_paper_thermal_20_AB[j], z, FQ_PAPER_THERMAL_20_NX + FQ_PAPER_THERMAL_20_NU),
                                            fq_paper_thermal_20_AB_SHIFT[j]), INT32_MAX);
        }
    }
    out->fault = s->fault;
}
