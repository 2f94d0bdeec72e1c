/*
 * controller.c - active flutter suppression: discrete LQR on the Kalman current estimate,
 * 32-bit fixed point with 64-bit accumulators (integer arithmetic only).
 *
 * case:              paper-dual
 * design.json:       sha256 ec5d54f79cf350237ba53915d64aa659652256c247d808d9dd3f0e3665b464b7
 * design generator:  flutterquell 0.1.0 (design.json generator.version)
 * code generator:    flutterquell codegen 0.1.0
 * numeric type:      fixed (32-bit Q-format data, 64-bit accumulators; fq_paper_dual_q)
 * Generated file: do not edit; regenerate with `flutterquell codegen DIR --type fixed --prefix fq_paper_dual` (formats from signal_ranges.json).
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
static const int32_t fq_paper_dual_RC[FQ_PAPER_DUAL_NY][FQ_PAPER_DUAL_NX] = {
    {
        -23594351, -17877329, -4151523, 5879281, -12704366, 4967870,
        5660101, -4091636, -509920, -641207, 2784310, 660358,
        1139001, 3216246, 0, 0, 0, 0,
        0, 0, 0, 0, 0, 0,
        0, 0, 0, 0
    },
    {
        -46358667, 22606832, 23176004, -13030416, -19749999, 1967833,
        -5399915, -2174620, 5861754, -3125129, -1967169, 3013947,
        2726143, 7186131, 0, 0, 0, 0,
        0, 0, 0, 0, 0, 0,
        0, 0, 0, 0
    }
};

/*
 * RD: -D (design.json active.discrete_model.D), p x m, in the innovation rows' scaling.
 */
static const int32_t fq_paper_dual_RD[FQ_PAPER_DUAL_NY][FQ_PAPER_DUAL_NU] = {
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
static const int32_t fq_paper_dual_RY[FQ_PAPER_DUAL_NY] = {
    67108864, 67108864
};

/*
 * R_SHIFT: rounding shift of each innovation sum to the format of r.
 */
static const uint8_t fq_paper_dual_R_SHIFT[FQ_PAPER_DUAL_NY] = {
    24u, 25u
};

/*
 * ZX: the unit coefficient of xp in each correction row's scaling (a power of two).
 */
static const int32_t fq_paper_dual_ZX[FQ_PAPER_DUAL_NX] = {
    536870912, 536870912, 536870912, 536870912, 536870912, 536870912, 536870912, 536870912,
    536870912, 536870912, 536870912, 536870912, 536870912, 536870912, 536870912, 536870912,
    536870912, 536870912, 536870912, 536870912, 536870912, 536870912, 536870912, 536870912,
    536870912, 536870912, 536870912, 536870912
};

/*
 * M: Kalman current-estimator gain (design.json active.observer.M), 2n x p, row-scaled;
 * xh = ZX xp + M r.
 */
static const int32_t fq_paper_dual_M[FQ_PAPER_DUAL_NX][FQ_PAPER_DUAL_NY] = {
    {
        229905599, 159054986
    },
    {
        375332290, -239917034
    },
    {
        159562742, 7315846
    },
    {
        46352967, -9071344
    },
    {
        96144133, 6202442
    },
    {
        203179930, -2293909
    },
    {
        259345627, 61478616
    },
    {
        -340835118, 181946283
    },
    {
        -259292020, 80781790
    },
    {
        -291302197, 141539945
    },
    {
        711018000, -217333282
    },
    {
        86837794, 198011547
    },
    {
        415137097, -185924489
    },
    {
        198207514, 198465871
    },
    {
        226972143, 392468411
    },
    {
        349850261, -77599894
    },
    {
        -108314354, -82759632
    },
    {
        -451695462, 376458331
    },
    {
        566303343, 187860100
    },
    {
        -498047822, 140265753
    },
    {
        -373856971, 199726940
    },
    {
        315265034, -33104012
    },
    {
        40921077, -305755606
    },
    {
        373137067, 257057819
    },
    {
        -4153006, 66318144
    },
    {
        -233461196, -304645434
    },
    {
        28911929, -263396260
    },
    {
        30651829, -230031165
    }
};

/*
 * Z_SHIFT: rounding shift of each correction sum to the format of xh.
 */
static const uint8_t fq_paper_dual_Z_SHIFT[FQ_PAPER_DUAL_NX] = {
    29u, 29u, 29u, 29u, 29u, 29u, 29u, 29u, 29u, 29u, 29u, 30u, 29u, 29u, 29u, 29u,
    29u, 29u, 29u, 29u, 29u, 29u, 29u, 29u, 29u, 29u, 29u, 29u
};

/*
 * NK: -K, the discrete LQR gain (design.json active.lqr.K), m x 2n, row-scaled; u = NK xh.
 */
static const int32_t fq_paper_dual_NK[FQ_PAPER_DUAL_NU][FQ_PAPER_DUAL_NX] = {
    {
        -41770069, 60157118, -12264177, 54032290, 11722443, 4677518,
        -3435298, -9666988, -999690, 4913619, -4254406, -11329821,
        -17797264, -7584025, -52096895, 31861163, 6653845, -26057617,
        26270684, 34692004, 33010211, -533690, -19999605, 17624222,
        -45058839, -21704018, -694452, -39697571
    },
    {
        25049127, -3602046, 4714644, 1023658, -14877141, 1493449,
        -6799572, 11781842, 2504398, 9486871, 7470890, 5511188,
        9916489, -6126769, -14766424, 62022691, 18195870, 10592901,
        -22220284, 14080050, -12611071, 11835447, 2544867, 13304722,
        3771943, 4721610, 2501087, -6885569
    }
};

/*
 * K_SHIFT: rounding shift of each command sum to the format of u.
 */
static const uint8_t fq_paper_dual_K_SHIFT[FQ_PAPER_DUAL_NU] = {
    24u, 22u
};

/*
 * VQ: V_max per patch (design.json active.V_max) scaled for volts = VQ u.
 */
static const int32_t fq_paper_dual_VQ[FQ_PAPER_DUAL_NU] = {
    2097152000, 2097152000
};

/*
 * V_SHIFT: rounding shift of each volts product to the format of volts.
 */
static const uint8_t fq_paper_dual_V_SHIFT[FQ_PAPER_DUAL_NU] = {
    30u, 30u
};

/*
 * AB: [Ad | Bd] (design.json active.discrete_model.A, B), 2n x (2n+m), row-scaled;
 * xp = AB [xh; u]; state [q, dq/dt] modal, mass-normalised.
 */
static const int32_t fq_paper_dual_AB[FQ_PAPER_DUAL_NX][FQ_PAPER_DUAL_NX + FQ_PAPER_DUAL_NU] = {
    {
        67061931, -95249, -21425, 10513, -15409, 1891,
        -20327, 7309, 1836, -13581, 3178, 882,
        2538, -5189, 3429582, -7617, -1678, 1107,
        -911, -2459, -1214, 313, 239, -2298,
        797, 164, 468, -1013, 6866, 4073
    },
    {
        380553, 66813553, 5967, 242298, -260744, 61647,
        -4500, -21385, -522, -26790, -32959, -11555,
        1865, -48188, 5376, 13697462, 3167, 9699,
        -10932, 4549, -4503, 965, -224, -5176,
        -3540, -1342, 917, -7540, 4741, -32916
    },
    {
        85585, -6250, 66720485, -205579, -247538, -8549,
        11391, 10577, -1341, -7867, 9790, -2763,
        -34575, -18678, 1245, 2333, 13680553, -7034,
        -9227, -566, 591, 1393, 3901, -1512,
        1541, 30, -4780, -2823, 2334, -7034
    },
    {
        -42292, -242106, 205508, 65992488, -4352, 5459,
        141632, 227123, -17339, 45617, -6255, 7588,
        -10370, 20285, 769, -13702, 14008, 6815914,
        -2657, 247, 9940, 16677, -2914, 7811,
        2359, -701, -1279, 3343, 38501, -24141
    },
    {
        61725, 260514, 247457, 5089, 65824449, 727,
        105106, 43666, -16339, -134329, 11930, 7451,
        8192, -30023, 287, 13767, 15368, -2332,
        6812499, 198, 7464, 2562, -2619, -21389,
        -410, -1632, -931, -5441, -40579, 46777
    },
    {
        -27873, -246482, 34153, -22913, -2444, 65575306,
        -189600, 280925, 15241, 215, -6527, 3610,
        -2586, 1217, -10779, -15487, 2410, -1036,
        214, 13600723, -12833, 19802, 1907, 1517,
        -656, -372, -733, 1012, -118664, -72239
    },
    {
        325100, 19167, -46106, -566610, -420422, 189540,
        64577835, 6822, -11662, -9617, -253513, -143559,
        99077, -29393, 6249, -15345, -3900, -18913,
        -13847, 13128, 13532757, -14, -588, 1990,
        -34908, -21262, 14079, -3898, -39429, 77065
    },
    {
        -116604, 85177, -42853, -908748, -174543, -280992,
        -8017, 64125183, -7679, -113, 41288, -112730,
        370690, 25671, -2730, 15451, -279, -28881,
        -6834, -18697, -1031, 13499995, -590, -81,
        6649, -17678, 52439, 2126, 17077, -81813
    },
    {
        -117503, 8972, 16080, 277906, 261603, -60898,
        47068, 30744, 63582858, -7447, -19768, 284750,
        92483, 19204, -2108, -593, 33431, 7376,
        7445, -4539, 5246, 3036, 26937063, -2757,
        -3136, 41532, 11859, 2347, 22609, -22869
    },
    {
        871292, 431563, 127266, -731065, 2151917, -1222,
        37907, -292, 7474, 63426303, 221846, 132959,
        114973, -725929, 11451, 17622, 5273, -18889,
        61975, 2865, 9192, -147, -705, 26922962,
        32590, 19719, 19739, -112492, -120052, -198072
    },
    {
        -204340, 524775, -157584, 92028, -190964, 27329,
        1014440, -165261, 19767, -221893, 62306303, 32197,
        -38144, 14126, -656, 43661, -9231, 15864,
        -14643, 2351, 69561, -9417, 2308, -28451,
        26753909, 368, -6905, 8063, 225626, -168591
    },
    {
        -56143, 184254, 42888, -120104, -115595, -13765,
        574851, 451996, -285320, -133033, -31919, 61350372,
        38672, 15708, -621, 14552, 6136, -10982,
        -14427, -2656, 36528, 26804, -36986, -16912,
        -8457, 26625351, 9271, 5882, 40835, -68581
    },
    {
        -163652, -32443, 553750, 173196, -124955, 12375,
        -396484, -1484006, -92172, -115415, 38678, -38993,
        61018556, 50516, -1869, 2944, 37741, 6513,
        -12383, 106, -26399, -99358, -13569, -12031,
        3697, -1452, 26572540, 6894, 74137, -135087
    },
    {
        341548, 776744, 300363, -328782, 491918, -5240,
        117649, -101164, -19080, 729085, -15559, -16594,
        -50366, 59034943, 3535, 46327, 18684, -9161,
        11811, 1295, 8426, -9757, -2935, 88601,
        3886, 1382, -7071, 26317554, 63744, 52177
    },
    {
        -1838832, -3716664, -835884, 407685, -598452, 76201,
        -788002, 283288, 71009, -524400, 122170, 33979,
        97099, -195335, 66843709, -424058, -94012, 50136,
        -45735, -93314, -74270, 21889, 14169, -125501,
        39426, 8735, 24887, -52903, 268806, 159302
    },
    {
        3708746, -2886436, 57015, 2357056, -2535648, 598575,
        -42466, -207077, -4854, -257780, -318061, -111179,
        17169, -458412, 84130, 66557346, 32830, 134838,
        -149916, 64780, -45318, 2308, -2515, -68068,
        -56266, -20701, 10127, -104969, 46560, -321462
    },
    {
        833836, -61937, -3789094, -1998316, -2405541, -83118,
        109598, 101666, -14397, -75505, 93968, -26849,
        -331563, -177850, 19266, 20619, 66361646, -102714,
        -131064, -8362, 9514, 17048, 37005, -19899,
        21459, -1532, -69313, -39726, 22856, -68672
    },
    {
        -822621, -4705746, 3994055, -21746427, -80200, 103292,
        2738820, 4385684, -334024, 879348, -124284, 145707,
        -194013, 384010, 7886, -428299, 409633, 65644500,
        -53071, 8392, 287552, 475149, -79621, 212471,
        37323, -3574, -38290, 91504, 749005, -470501
    },
    {
        1200484, 5060789, 4807285, 102667, -25012002, 15075,
        2030475, 843314, -314680, -2588081, 228516, 144131,
        159966, -564891, 15928, 441867, 464128, -43591,
        65521964, 4333, 214897, 78887, -72524, -594170,
        7808, -21763, -7074, -144791, -788848, 911244
    },
    {
        -274586, -2392100, 331617, -227511, -21103, -14908084,
        -1830992, 2709369, 146889, 1843, -61126, 35211,
        -22282, 11243, -107064, -232731, 34856, -13970,
        1715, 65203276, -187756, 285757, 28660, 14847,
        -10621, -1185, -8683, 10595, -1153181, -702876
    },
    {
        3150717, 180998, -449802, -5478167, -4060520, 1829961,
        -24551260, 59500, -111242, -92004, -2427129, -1370552,
        945420, -279116, 87777, -142395, -53357, -278184,
        -204426, 190584, 64210693, 1972, -13444, 12886,
        -506753, -301139, 202097, -57236, -384347, 747711
    },
    {
        -1128026, 829514, -415393, -8772439, -1685701, -2710186,
        -83346, -28914045, -73525, -2051, 394800, -1074492,
        3532019, 244734, -36170, 178296, -17121, -431828,
        -95435, -275080, -12833, 63742064, -10839, -919,
        91763, -245817, 753485, 37633, 166397, -792826
    },
    {
        -567925, 44399, 78279, 1338623, 1259068, -293305,
        227894, 147857, -17051375, -35959, -94541, 1355397,
        440724, 91213, -15125, -1314, 164226, 58930,
        57870, -32158, 33266, 19812, 63256893, -15818,
        -21761, 295385, 88099, 17736, 109603, -110777
    },
    {
        4210863, 2086233, 616443, -3521797, 10364286, -5836,
        183345, -3113, 35506, -17813731, 1058615, 632759,
        546428, -3430417, 92028, 157820, 46941, -152706,
        480180, 13594, 50751, -786, -910, 63135719,
        231259, 139400, 133497, -783710, -581376, -957572
    },
    {
        -980232, 2524108, -759844, 437137, -926550, 134470,
        4857286, -789317, 94323, -1058696, -23148618, 152283,
        -180033, 65020, -11756, 298721, -71078, 84073,
        -86721, 16012, 505553, -73075, 17757, -211444,
        61946190, 12509, -45921, 43438, 1087436, -811301
    },
    {
        -268145, 884730, 204056, -581864, -559303, -65417,
        2744399, 2155543, -1359683, -633080, -152232, -27686169,
        183563, 73048, -5351, 101105, 36598, -62965,
        -79119, -15063, 272382, 204913, -273783, -125996,
        -51358, 61007601, 57507, 33437, 196272, -329339
    },
    {
        -785768, -158778, 2657470, 847610, -594797, 63595,
        -1891584, -7073002, -438167, -548855, 184142, -183590,
        -29258306, 238063, -15903, 8498, 274983, 46135,
        -69942, 2712, -193651, -727192, -96155, -96659,
        30795, -19980, 60642689, 50042, 356409, -647712
    },
    {
        1644285, 3714771, 1435174, -1571473, 2359138, -24002,
        559075, -478391, -90172, 3452017, -73943, -78436,
        -236282, -38591010, 31502, 353848, 140473, -71766,
        98419, 5333, 60259, -63698, -20476, 670448,
        13241, 964, -50699, 58755565, 303227, 247989
    }
};

/*
 * AB_SHIFT: rounding shift of each prediction sum to the format of xp.
 */
static const uint8_t fq_paper_dual_AB_SHIFT[FQ_PAPER_DUAL_NX] = {
    26u, 26u, 26u, 26u, 26u, 26u, 26u, 26u, 26u, 26u, 26u, 25u, 26u, 26u, 26u, 26u,
    26u, 26u, 26u, 26u, 26u, 26u, 26u, 26u, 26u, 26u, 26u, 26u
};

/*
 * y_offset: sensor readings at the linearisation point (design.json active.observer.y_offset,
 * zeros when absent), in the readings' formats; subtracted from every reading.
 */
static const int32_t fq_paper_dual_y_offset[FQ_PAPER_DUAL_NY] = {
    0, 0
};

/*
 * u_max: command limit (design.json active.u_max) in each command's format, rounded toward zero.
 */
static const int32_t fq_paper_dual_u_max[FQ_PAPER_DUAL_NU] = {
    1073741824, 1073741824
};

void fq_paper_dual_init(fq_paper_dual_state *s)
{
    fq_paper_dual_reset(s);
}

void fq_paper_dual_reset(fq_paper_dual_state *s)
{
    uint32_t j;
    for (j = 0u; j < FQ_PAPER_DUAL_NX; j++) {
        s->xp[j] = 0;
    }
    for (j = 0u; j < FQ_PAPER_DUAL_NU; j++) {
        s->u_prev[j] = 0;
    }
    s->fault = 0u;
}

void fq_paper_dual_step(fq_paper_dual_state *s, const fq_paper_dual_inputs *in, fq_paper_dual_outputs *out)
{
    uint8_t bad = 0u;
    uint32_t i;
    uint32_t j;

    for (i = 0u; i < FQ_PAPER_DUAL_NY; i++) {
        if (in->y[i] == FQ_PAPER_DUAL_Q_INVALID) {
            bad = 1u;
        }
    }
    out->input_fault = bad;
    if (bad != 0u) {
        /* invalid reading: zero command, latch the fault, restart the estimate */
        s->fault = 1u;
        for (j = 0u; j < FQ_PAPER_DUAL_NX; j++) {
            s->xp[j] = 0;
        }
        for (i = 0u; i < FQ_PAPER_DUAL_NU; i++) {
            s->u_prev[i] = 0;
            out->u[i] = 0;
            out->volts[i] = 0;
        }
    } else {
        fq_paper_dual_q r[FQ_PAPER_DUAL_NY];            /* innovation */
        fq_paper_dual_q z[FQ_PAPER_DUAL_NX + FQ_PAPER_DUAL_NU]; /* [xh; u]: corrected estimate, then the command */
        /* correct: r = (y - y_offset) - C xp - D u_prev (RC = -C, RD = -D);  xh = xp + M r */
        for (i = 0u; i < FQ_PAPER_DUAL_NY; i++) {
            const fq_paper_dual_q d = fq_sat_q((int64_t)in->y[i] - (int64_t)fq_paper_dual_y_offset[i], INT32_MAX);
            const int64_t acc = (fq_dot_q(fq_paper_dual_RC[i], s->xp, FQ_PAPER_DUAL_NX)
                                 + fq_dot_q(fq_paper_dual_RD[i], s->u_prev, FQ_PAPER_DUAL_NU))
                                + ((int64_t)fq_paper_dual_RY[i] * (int64_t)d);
            r[i] = fq_sat_q(fq_rshift_q(acc, fq_paper_dual_R_SHIFT[i]), INT32_MAX);
        }
        for (j = 0u; j < FQ_PAPER_DUAL_NX; j++) {
            const int64_t acc = ((int64_t)fq_paper_dual_ZX[j] * (int64_t)s->xp[j])
                                + fq_dot_q(fq_paper_dual_M[j], r, FQ_PAPER_DUAL_NY);
            z[j] = fq_sat_q(fq_rshift_q(acc, fq_paper_dual_Z_SHIFT[j]), INT32_MAX);
        }
        /* command: u = sat(-K xh) (NK = -K); the new u is also the held command of the next sample */
        for (i = 0u; i < FQ_PAPER_DUAL_NU; i++) {
            const fq_paper_dual_q u = fq_sat_q(fq_rshift_q(fq_dot_q(fq_paper_dual_NK[i], z, FQ_PAPER_DUAL_NX),
                                                   fq_paper_dual_K_SHIFT[i]), fq_paper_dual_u_max[i]);
            z[FQ_PAPER_DUAL_NX + i] = u;
            s->u_prev[i] = u;
            out->u[i] = u;
            out->volts[i] = fq_sat_q(fq_rshift_q((int64_t)fq_paper_dual_VQ[i] * (int64_t)u, fq_paper_dual_V_SHIFT[i]),
                                     INT32_MAX);
        }
        /* predict: xp = A xh + B u = [A B] [xh; u] */
        for (j = 0u; j < FQ_PAPER_DUAL_NX; j++) {
            s->xp[j] = fq_sat_q(fq_rshift_q(fq_dot_q(fq_paper_dual_AB[j], z, FQ_PAPER_DUAL_NX + FQ_PAPER_DUAL_NU),
                                            fq_paper_dual_AB_SHIFT[j]), INT32_MAX);
        }
    }
    out->fault = s->fault;
}
