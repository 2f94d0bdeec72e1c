/*
 * controller.c - active flutter suppression: discrete LQR on the Kalman current estimate.
 *
 * case:              paper-thermal-20
 * design.json:       sha256 c93d3aeb2119c9022b75c2784d90d59a21b567b680a73ab882e2aa52c3535c77
 * design generator:  flutterquell 0.1.0 (design.json generator.version)
 * code generator:    flutterquell codegen 0.1.0
 * numeric type:      float (fq_paper_thermal_20_f_real)
 * Generated file: do not edit; regenerate with `flutterquell codegen DIR --type float --prefix fq_paper_thermal_20_f`.
 *
 * Multiply-adds per step: 984 (4 in fq_paper_thermal_20_f_output: the command up - KM r;
 * 980 in fq_paper_thermal_20_f_update: correction, prediction and the precomputed yp = C xp + D u,
 * up = -K xp); structural zeros of the tables are skipped at generation time. See
 * fq_paper_thermal_20_f_controller.h for the algorithm and the API.
 */
#include "fq_paper_thermal_20_f_controller.h"
#include "fq_util.h"

const char fq_paper_thermal_20_f_design_sha256[65] = "c93d3aeb2119c9022b75c2784d90d59a21b567b680a73ab882e2aa52c3535c77";
const char fq_paper_thermal_20_f_generator_version[27] = "flutterquell codegen 0.1.0";

/*
 * AB: the prediction matrices side by side, [Ad | Bd], 2n x (2n+m), row-major:
 * Ad discrete state matrix (design.json active.discrete_model.A, 2n x 2n) and Bd input
 * matrix (design.json active.discrete_model.B, 2n x m); ZOH at the sample period;
 * state [q, dq/dt] modal, mass-normalised; input u = V / V_max per patch.
 */
FQ_PAPER_THERMAL_20_F_DATA_SECTION static const fq_paper_thermal_20_f_real fq_paper_thermal_20_f_AB[FQ_PAPER_THERMAL_20_F_NX][FQ_PAPER_THERMAL_20_F_NX + FQ_PAPER_THERMAL_20_F_NU] = {
    {
        9.99726415e-01f, -1.83844520e-03f, -4.14187991e-04f, 2.15995213e-04f,
        -3.93636728e-04f, 4.65547520e-04f, -7.72291271e-04f, 2.96267914e-04f,
        1.17255870e-04f, -9.07501089e-04f, 3.03161651e-05f, 5.18054803e-05f,
        1.67530510e-04f, -5.20842790e-04f, 9.98621908e-05f, -7.41307389e-08f,
        -1.62928480e-08f, 2.44282923e-08f, -2.19879155e-08f, -4.40680594e-08f,
        -2.17375629e-08f, 5.59911628e-09f, 3.63033203e-09f, -4.04201792e-08f,
        9.33597644e-09f, 2.73870704e-09f, 8.35987368e-09f, -2.43429561e-08f,
        6.35542250e-08f, 3.80546510e-08f
    },
    {
        1.71063154e-03f, 9.97097492e-01f, -1.22690341e-04f, 2.03637360e-03f,
        -2.22982909e-03f, 1.35408284e-03f, 6.52449889e-05f, -6.35162753e-04f,
        -2.54119323e-06f, -8.40671943e-04f, -1.47203670e-03f, -4.93732747e-04f,
        3.13181299e-05f, -1.82199222e-03f, 4.41292798e-08f, 9.97519965e-05f,
        1.17910099e-08f, 8.43083185e-08f, -9.77041168e-08f, 4.90548437e-08f,
        -4.61285197e-08f, 6.75520528e-09f, -1.83970450e-09f, -4.54333779e-08f,
        -3.80036695e-08f, -1.37383900e-08f, 8.64160121e-09f, -7.16206188e-08f,
        3.28117373e-08f, -1.17128280e-07f
    },
    {
        3.83936509e-04f, -2.36526335e-04f, 9.96319234e-01f, -1.93178281e-03f,
        -2.24796846e-03f, -1.59777337e-04f, 4.72794694e-04f, 3.84974410e-04f,
        -2.14401109e-04f, -3.78376251e-04f, 3.96088435e-04f, -1.55061614e-04f,
        -1.34806382e-03f, -7.39369018e-04f, 1.03075104e-08f, 7.99145727e-09f,
        9.96653253e-05f, -6.45752820e-08f, -8.38665741e-08f, -5.11800424e-09f,
        1.36108911e-08f, 2.05592308e-08f, 3.98605771e-08f, -1.76422112e-08f,
        1.55413691e-08f, -4.90481600e-10f, -4.55542519e-08f, -2.77373413e-08f,
        1.08978080e-08f, -2.58222812e-08f
    },
    {
        -1.77299633e-04f, -2.48010084e-03f, 1.90209993e-03f, 9.86416876e-01f,
        -2.12272964e-04f, 4.33248642e-05f, 2.49938690e-03f, 4.10700915e-03f,
        -7.81143550e-04f, 1.43628998e-03f, -1.18448581e-04f, 5.43053087e-04f,
        -6.54004514e-04f, 7.96363805e-04f, 1.12701901e-08f, -6.63533015e-08f,
        6.32592290e-08f, 9.93408030e-05f, -3.59566599e-08f, -2.63861849e-11f,
        8.63180958e-08f, 1.50225603e-07f, -3.23326645e-08f, 6.59834640e-08f,
        3.30631096e-08f, -1.89803639e-09f, -2.01698462e-08f, 3.30577379e-08f,
        1.42380301e-07f, -9.12599560e-08f
    },
    {
        1.81445997e-04f, 2.62971874e-03f, 2.36796774e-03f, -1.24656566e-04f,
        9.84028220e-01f, -1.00089448e-04f, 1.96012598e-03f, 9.57604556e-04f,
        -7.50212814e-04f, -4.41682059e-03f, 6.48110989e-04f, 3.56149831e-04f,
        3.68160545e-04f, -1.35940197e-03f, -2.78392309e-09f, 6.44670877e-08f,
        7.01118807e-08f, -3.30088703e-08f, 9.92878850e-05f, -1.62489144e-09f,
        6.86036827e-08f, 2.70785847e-08f, -2.94764479e-08f, -1.82017104e-07f,
        -1.92501837e-09f, -1.86682509e-08f, -1.13360183e-08f, -6.06428969e-08f,
        -1.45507173e-07f, 1.77522793e-07f
    },
    {
        3.29262140e-04f, -9.45937645e-04f, 1.58562572e-04f, -1.64728030e-04f,
        -1.25747756e-04f, 9.80540633e-01f, -1.83895812e-03f, 2.51992163e-03f,
        3.49639013e-04f, -3.19829909e-04f, -3.61916347e-04f, -9.72043836e-06f,
        -3.23713175e-04f, -2.74507584e-05f, -4.83513567e-08f, -2.76490155e-08f,
        5.51094104e-09f, -6.98145897e-09f, -2.46746890e-09f, 9.91298730e-05f,
        -6.06038384e-08f, 8.74719603e-08f, 1.06448894e-08f, -2.13784057e-09f,
        -1.07128022e-08f, -5.32059463e-09f, -1.29925635e-08f, 3.94324529e-09f,
        -2.31473180e-07f, -1.34519965e-07f
    },
    {
        7.44798570e-04f, 2.37907967e-04f, 4.48258688e-05f, -2.78635160e-03f,
        -1.96313928e-03f, 1.69838290e-03f, 9.66659904e-01f, 4.02184611e-04f,
        2.57518142e-04f, -1.88890626e-04f, -4.59128153e-03f, -2.61329766e-03f,
        1.79900764e-03f, -7.07694096e-04f, 2.88506978e-08f, -4.00433713e-08f,
        -6.56396049e-10f, -9.03232191e-08f, -6.24709529e-08f, 5.76271297e-08f,
        9.86677696e-05f, 1.06402620e-08f, 1.44746579e-08f, 1.27680471e-08f,
        -1.54346893e-07f, -9.64603970e-08f, 6.29603392e-08f, -2.29009274e-08f,
        -7.52104228e-08f, 1.42038118e-07f
    },
    {
        -2.48885131e-04f, 1.62727141e-04f, -1.20803179e-05f, -4.37088031e-03f,
        -6.70297653e-04f, -2.72291526e-03f, 2.64160015e-04f, 9.60057795e-01f,
        -2.88805546e-04f, 3.05289141e-04f, 8.51833553e-04f, -2.04624911e-03f,
        6.64719706e-03f, 6.41639112e-04f, -1.25512472e-08f, 3.31577539e-08f,
        7.23559657e-09f, -1.33216162e-07f, -2.73488343e-08f, -8.78607480e-08f,
        6.01920691e-09f, 9.84368016e-05f, -6.99789693e-09f, 9.83951676e-09f,
        3.42073996e-08f, -8.11918710e-08f, 2.31385584e-07f, 1.34566500e-08f,
        3.36101600e-08f, -1.49164748e-07f
    },
    {
        -1.56766808e-04f, 3.77138676e-05f, -1.25130289e-04f, 5.14537154e-04f,
        4.69939841e-04f, -2.18704503e-04f, 6.94605464e-04f, -2.25558438e-06f,
        9.53479648e-01f, -1.35631184e-04f, -3.79150879e-04f, 2.77256710e-03f,
        1.00092171e-03f, 2.00875249e-04f, -5.52134116e-09f, -4.78566520e-10f,
        4.23935944e-08f, 1.10251461e-08f, 1.13460965e-08f, -8.37008063e-09f,
        2.90941049e-08f, 2.60013766e-09f, 9.82498022e-05f, -9.54966151e-09f,
        -1.39186653e-08f, 9.98351410e-08f, 3.11063388e-08f, 5.89046145e-09f,
        2.19854552e-08f, -2.12314237e-08f
    },
    {
        1.12131704e-03f, 1.16635556e-03f, 2.12331623e-04f, -1.97133655e-03f,
        5.61588490e-03f, -3.29717150e-04f, 1.68865532e-04f, 3.06148315e-04f,
        3.45895592e-06f, 9.50854182e-01f, 1.87619147e-03f, 1.20851968e-03f,
        7.45468773e-04f, -6.14006585e-03f, 2.74967178e-08f, 2.17981793e-08f,
        2.14237073e-09f, -4.81635141e-08f, 1.53916517e-07f, -2.52252308e-09f,
        2.46617109e-08f, 9.86935955e-09f, -4.88250684e-09f, 9.81829289e-05f,
        6.89692641e-08f, 4.46875958e-08f, 3.63041650e-08f, -2.42114368e-07f,
        -1.07310079e-07f, -1.76803141e-07f
    },
    {
        -4.44804813e-04f, 9.83361853e-04f, -3.36427125e-04f, 3.31422751e-04f,
        -2.44987023e-04f, -1.12392307e-04f, 4.87596169e-03f, -6.89001230e-04f,
        -9.03656928e-06f, -2.26686383e-03f, 9.34636712e-01f, 7.61039482e-05f,
        -8.78656458e-04f, 1.05981642e-04f, -6.67625644e-09f, 4.39702497e-08f,
        -9.00488306e-09f, 4.76980446e-08f, -3.15498916e-08f, -2.36845388e-09f,
        1.63103650e-07f, -1.75166068e-08f, -1.50068591e-09f, -7.00986007e-08f,
        9.75955918e-05f, -9.20078591e-09f, -3.43005908e-08f, 2.11851159e-08f,
        2.05139031e-07f, -1.58356315e-07f
    },
    {
        -7.94311854e-05f, 3.67360306e-04f, 4.93701118e-05f, -2.22045692e-05f,
        -1.93939690e-04f, -1.41759723e-04f, 2.74932873e-03f, 2.16884771e-03f,
        -2.54914118e-03f, -1.27410516e-03f, -5.22871094e-04f, 9.20460701e-01f,
        5.91996104e-05f, 2.70140881e-04f, -1.67219449e-09f, 1.50534483e-08f,
        6.25223029e-09f, -2.05363495e-08f, -3.66626089e-08f, -9.67817826e-09f,
        8.36060110e-08f, 6.04250232e-08f, -7.90130343e-08f, -3.87514838e-08f,
        -2.93032176e-08f, 9.71280970e-05f, 1.33477496e-08f, 1.98120720e-08f,
        3.74147966e-08f, -6.43377689e-08f
    },
    {
        -2.12798914e-04f, -1.12996102e-04f, 1.23365608e-03f, 1.39054478e-04f,
        -2.32237842e-04f, -2.17275621e-04f, -1.90305908e-03f, -7.20068160e-03f,
        -7.23122328e-04f, -1.40619453e-03f, -1.61556323e-04f, -6.66182139e-04f,
        9.15929794e-01f, 2.19593727e-04f, -4.42404735e-09f, 3.65385167e-09f,
        4.09555057e-08f, 6.35355191e-09f, -3.10806527e-08f, -9.40247702e-09f,
        -6.13438900e-08f, -2.33830846e-07f, -2.68144671e-08f, -3.60921426e-08f,
        -1.01512274e-08f, -1.10876268e-08f, 9.69552420e-05f, 7.12755943e-09f,
        6.66048905e-08f, -1.25049297e-07f
    },
    {
        2.64623377e-04f, 1.78838277e-03f, 6.58036734e-04f, -7.29133200e-04f,
        9.11245705e-04f, -7.51091575e-05f, 3.90368019e-04f, -3.09333467e-04f,
        -1.56747585e-04f, 7.44547974e-03f, -1.69976382e-04f, -3.09375282e-05f,
        -7.22961267e-04f, 8.87653649e-01f, 2.17522111e-09f, 4.98333392e-08f,
        1.92529299e-08f, -1.83014901e-08f, 1.59105173e-08f, 2.25928187e-09f,
        1.40427936e-08f, -1.84309581e-08f, -6.14299678e-09f, 2.16000814e-07f,
        1.16806298e-08f, 9.56531121e-09f, -2.46905447e-08f, 9.60569596e-05f,
        6.22481195e-08f, 4.89011818e-08f
    },
    {
        -5.49010324e+00f, -3.67463150e+01f, -8.27632713e+00f, 4.29467344e+00f,
        -7.83864689e+00f, 9.33998585e+00f, -1.53553905e+01f, 5.89108086e+00f,
        2.32434773e+00f, -1.79584332e+01f, 5.76166451e-01f, 1.02113378e+00f,
        3.28550553e+00f, -1.01155605e+01f, 9.97153938e-01f, -2.09362106e-03f,
        -4.63495031e-04f, 5.59510489e-04f, -5.69828844e-04f, -7.24521116e-04f,
        -6.90211658e-04f, 2.10018596e-04f, 1.11284076e-04f, -1.10720959e-03f,
        1.96039968e-04f, 7.17443982e-05f, 2.21869850e-04f, -6.55537355e-04f,
        1.27200445e-03f, 7.61299103e-04f
    },
    {
        3.41696587e+01f, -5.80726624e+01f, -2.46477485e+00f, 4.06010666e+01f,
        -4.44356155e+01f, 2.69629173e+01f, 1.36459363e+00f, -1.26476002e+01f,
        -3.83855961e-02f, -1.65956478e+01f, -2.91357841e+01f, -9.74274826e+00f,
        5.61771214e-01f, -3.55830231e+01f, 1.45175145e-03f, 9.94075716e-01f,
        1.94399632e-04f, 2.36129388e-03f, -2.69290176e-03f, 1.42925396e-03f,
        -8.98091588e-04f, -7.63896824e-05f, -3.73882394e-05f, -1.18412380e-03f,
        -1.24563533e-03f, -4.37259558e-04f, 1.82162708e-04f, -2.02629785e-03f,
        6.56562333e-04f, -2.34238338e-03f
    },
    {
        7.66628933e+00f, -4.73603058e+00f, -7.35587845e+01f, -3.85003777e+01f,
        -4.47835197e+01f, -3.18118000e+00f, 9.37951565e+00f, 7.61394644e+00f,
        -4.38052988e+00f, -7.46969795e+00f, 7.80106831e+00f, -3.08646607e+00f,
        -2.65200443e+01f, -1.44470720e+01f, 3.33888311e-04f, 8.05290620e-05f,
        9.92086291e-01f, -1.93191378e-03f, -2.42216373e-03f, -1.55393922e-04f,
        4.28456115e-04f, 5.37618820e-04f, 7.22418248e-04f, -4.76974266e-04f,
        4.40737291e-04f, -6.11750802e-05f, -1.35322509e-03f, -7.95859378e-04f,
        2.18129760e-04f, -5.16145548e-04f
    },
    {
        -3.53567553e+00f, -4.94243202e+01f, 3.79010468e+01f, -2.70989258e+02f,
        -4.18044186e+00f, 8.25785220e-01f, 4.95694504e+01f, 8.13331604e+01f,
        -1.54359198e+01f, 2.83824501e+01f, -2.50277543e+00f, 1.07390060e+01f,
        -1.27618542e+01f, 1.55024157e+01f, 1.65366801e-04f, -2.15115468e-03f,
        1.89572654e-03f, 9.82310534e-01f, -7.86910765e-04f, 1.35163109e-05f,
        2.55211978e-03f, 4.35807696e-03f, -9.03075153e-04f, 1.79172680e-03f,
        6.16990845e-04f, 1.42660079e-04f, -6.16544334e-04f, 9.19608050e-04f,
        2.83905561e-03f, -1.82149757e-03f
    },
    {
        3.61645865e+00f, 5.23776627e+01f, 4.71645927e+01f, -2.44720578e+00f,
        -3.18541595e+02f, -1.97180200e+00f, 3.88404694e+01f, 1.89611473e+01f,
        -1.48190737e+01f, -8.72551041e+01f, 1.28138418e+01f, 7.10955048e+00f,
        7.38019133e+00f, -2.63785172e+01f, 5.28361034e-06f, 2.16354989e-03f,
        2.18797405e-03f, -6.98753458e-04f, 9.80458558e-01f, -6.56439661e-05f,
        2.01804703e-03f, 8.58159794e-04f, -8.35706713e-04f, -5.09226741e-03f,
        1.77122012e-04f, -2.52279278e-04f, -1.01821497e-04f, -1.65225449e-03f,
        -2.89950380e-03f, 3.54141789e-03f
    },
    {
        6.54837608e+00f, -1.88300323e+01f, 3.15449166e+00f, -3.30031610e+00f,
        -2.48869705e+00f, -3.87671478e+02f, -3.64283867e+01f, 4.98530693e+01f,
        6.91115093e+00f, -6.33065510e+00f, -7.09602070e+00f, -1.61888555e-01f,
        -6.29533100e+00f, -5.54091573e-01f, -8.52703524e-04f, -8.66348564e-04f,
        1.62808006e-04f, -1.94402863e-04f, -9.08637448e-05f, 9.76149976e-01f,
        -1.81891909e-03f, 2.57966714e-03f, 3.28246329e-04f, -1.49224026e-04f,
        -3.32873780e-04f, -1.08687724e-04f, -3.64828738e-04f, 6.90534143e-05f,
        -4.61076340e-03f, -2.68116011e-03f
    },
    {
        1.48051376e+01f, 4.70760584e+00f, 8.69207442e-01f, -5.52620621e+01f,
        -3.89009094e+01f, 3.36364975e+01f, -6.62743530e+02f, 7.86410093e+00f,
        5.09318972e+00f, -3.75158954e+00f, -9.02164688e+01f, -5.11875877e+01f,
        3.52479782e+01f, -1.37997875e+01f, 8.22628266e-04f, -7.15896429e-04f,
        1.73205854e-06f, -2.72758980e-03f, -1.89727440e-03f, 1.71260629e-03f,
        9.62325633e-01f, 3.44525528e-04f, 3.73536604e-04f, 1.90157822e-04f,
        -4.59231902e-03f, -2.78195017e-03f, 1.84728845e-03f, -6.89226727e-04f,
        -1.49960257e-03f, 2.82396073e-03f
    },
    {
        -4.94038916e+00f, 3.26324701e+00f, -2.46649131e-01f, -8.65707550e+01f,
        -1.32654219e+01f, -5.38772507e+01f, 5.14822769e+00f, -7.93138550e+02f,
        -5.68318462e+00f, 5.98552608e+00f, 1.66930923e+01f, -4.00228615e+01f,
        1.29997665e+02f, 1.25359316e+01f, -3.32339725e-04f, 7.12900423e-04f,
        1.39351687e-04f, -4.10840660e-03f, -7.67400488e-04f, -2.65536550e-03f,
        2.06880926e-04f, 9.55534518e-01f, -2.35231419e-04f, 2.96747545e-04f,
        9.61391896e-04f, -2.28940463e-03f, 6.79705106e-03f, 4.79963550e-04f,
        6.69523608e-04f, -2.96221091e-03f
    },
    {
        -3.10738540e+00f, 7.51923919e-01f, -2.48034739e+00f, 1.01725454e+01f,
        9.28046894e+00f, -4.31949568e+00f, 1.37063065e+01f, -4.63985279e-02f,
        -9.22541626e+02f, -2.66435814e+00f, -7.44676256e+00f, 5.41794510e+01f,
        1.95777721e+01f, 3.91638422e+00f, -1.62107899e-04f, 3.21438711e-06f,
        7.97967543e-04f, 3.90900386e-04f, 3.82087717e-04f, -2.39229950e-04f,
        8.09182646e-04f, 5.06351280e-05f, 9.49629545e-01f, -2.34450315e-04f,
        -4.02513077e-04f, 2.90043652e-03f, 9.49652866e-04f, 1.83559066e-04f,
        4.36392118e-04f, -4.21192148e-04f
    },
    {
        2.22263718e+01f, 2.31309395e+01f, 4.22165585e+00f, -3.89896545e+01f,
        1.11019806e+02f, -6.52209139e+00f, 3.33353925e+00f, 6.00866556e+00f,
        6.56513646e-02f, -9.74496338e+02f, 3.67472229e+01f, 2.35975666e+01f,
        1.45292759e+01f, -1.19095985e+02f, 9.22342064e-04f, 8.24460993e-04f,
        1.14050657e-04f, -1.61690521e-03f, 4.93594306e-03f, -1.61066389e-04f,
        5.44864160e-04f, 2.97848484e-04f, -9.55212017e-05f, 9.47421908e-01f,
        1.99068198e-03f, 1.28645869e-03f, 9.66176623e-04f, -6.82815490e-03f,
        -2.12977291e-03f, -3.50423343e-03f
    },
    {
        -8.77985764e+00f, 1.94088535e+01f, -6.64856482e+00f, 6.48702335e+00f,
        -4.88106155e+00f, -2.17338157e+00f, 9.58274689e+01f, -1.35035267e+01f,
        -1.65984780e-01f, -4.44157600e+01f, -1.29197119e+03f, 1.49965966e+00f,
        -1.70766220e+01f, 1.94919276e+00f, -2.81850924e-04f, 1.19978515e-03f,
        -2.91414472e-04f, 1.05308404e-03f, -7.06177787e-04f, -8.40832727e-05f,
        4.86071873e-03f, -5.77073719e-04f, -3.24415996e-05f, -2.14500073e-03f,
        9.30382669e-01f, -1.56023569e-04f, -9.70226945e-04f, 4.52198641e-04f,
        4.05478943e-03f, -3.12655908e-03f
    },
    {
        -1.56089747e+00f, 7.23470545e+00f, 9.65974271e-01f, -4.67547953e-01f,
        -3.83102298e+00f, -2.77692819e+00f, 5.38881302e+01f, 4.24847717e+01f,
        -4.98729095e+01f, -2.48923664e+01f, -1.01826706e+01f, -1.56829773e+03f,
        1.13396692e+00f, 5.15953684e+00f, -5.97512553e-05f, 4.20854951e-04f,
        1.39487587e-04f, -4.12352412e-04f, -7.87904835e-04f, -2.38410896e-04f,
        2.57410575e-03f, 1.92148250e-03f, -2.41522421e-03f, -1.19205785e-03f,
        -7.52530177e-04f, 9.16411698e-01f, 2.82475958e-04f, 4.79507813e-04f,
        7.37559749e-04f, -1.26740022e-03f
    },
    {
        -4.19302130e+00f, -2.24349689e+00f, 2.42826729e+01f, 2.85284233e+00f,
        -4.54071188e+00f, -4.20627689e+00f, -3.72945023e+01f, -1.40894470e+02f,
        -1.41125689e+01f, -2.74877243e+01f, -3.12233400e+00f, -1.29496117e+01f,
        -1.65631689e+03f, 4.25638533e+00f, -1.59125440e-04f, 3.31900301e-05f,
        1.22401572e-03f, 1.73391076e-04f, -6.89858978e-04f, -2.57850945e-04f,
        -1.85033295e-03f, -7.03171268e-03f, -7.71213789e-04f, -1.18482159e-03f,
        -2.53785081e-04f, -4.41658252e-04f, 9.11489069e-01f, 2.14206171e-04f,
        1.31257798e-03f, -2.46015168e-03f
    },
    {
        5.22651911e+00f, 3.50833244e+01f, 1.28953171e+01f, -1.43029728e+01f,
        1.79442368e+01f, -1.46731865e+00f, 7.61885595e+00f, -5.98181009e+00f,
        -3.04433966e+00f, 1.44807877e+02f, -3.34148073e+00f, -6.31462157e-01f,
        -1.39531794e+01f, -2.20272217e+03f, 1.33035355e-04f, 1.58619951e-03f,
        6.01426174e-04f, -6.06875459e-04f, 6.22751075e-04f, 1.88963222e-05f,
        4.07956919e-04f, -4.65283549e-04f, -1.73440800e-04f, 6.75653294e-03f,
        1.70542975e-04f, 1.76381785e-04f, -7.27083243e-04f, 8.84352565e-01f,
        1.21730019e-03f, 9.55112453e-04f
    }
};

/*
 * C: output matrix (design.json active.discrete_model.C), p x 2n, row-major;
 * y = C x + D u_prev in the sensors' units. Only the first 14 columns are stored: the rest are zero in every row.
 */
FQ_PAPER_THERMAL_20_F_DATA_SECTION static const fq_paper_thermal_20_f_real fq_paper_thermal_20_f_C[FQ_PAPER_THERMAL_20_F_NY][14u] = {
    {
        2.81266570e+00f, 4.26228714e+00f, 9.89800155e-01f, -1.40172970e+00f,
        3.02895689e+00f, -2.36886501e+00f, -2.69894648e+00f, 1.95104384e+00f,
        4.86297518e-01f, 6.11502886e-01f, -2.65532517e+00f, -1.25953293e+00f,
        -1.08623588e+00f, -3.06725097e+00f
    },
    {
        2.76319194e+00f, -2.69494438e+00f, -2.76279497e+00f, 1.55334663e+00f,
        2.35438323e+00f, -4.69167978e-01f, 1.28744006e+00f, 5.18469870e-01f,
        -2.79510236e+00f, 1.49017763e+00f, 9.38019037e-01f, -2.87432408e+00f,
        -1.29992616e+00f, -3.42661428e+00f
    }
};

/*
 * K: discrete LQR gain (design.json active.lqr.K), m x 2n, row-major; u = -K xh;
 * the update precomputes up = -K xp for the next output.
 */
FQ_PAPER_THERMAL_20_F_DATA_SECTION static const fq_paper_thermal_20_f_real fq_paper_thermal_20_f_K[FQ_PAPER_THERMAL_20_F_NU][FQ_PAPER_THERMAL_20_F_NX] = {
    {
        2.41788013e+03f, -4.21529883e+03f, 4.57090088e+02f, -3.26100586e+03f,
        -1.26663452e+03f, -2.77191925e+02f, 1.01631897e+03f, 9.97530273e+02f,
        -6.84967346e+01f, -3.42598724e+02f, -8.55037537e+02f, 1.24887878e+03f,
        4.35514111e+03f, -1.48969983e+03f, 4.65745354e+00f, -3.29050004e-01f,
        2.28662834e-01f, 3.07894754e+00f, -2.97577190e+00f, -3.58805943e+00f,
        -2.40791225e+00f, 8.05219769e-01f, 1.97393167e+00f, -1.44542360e+00f,
        3.89850330e+00f, 2.09952497e+00f, 1.18510747e+00f, 3.53855252e+00f
    },
    {
        -2.38742554e+03f, -2.82878003e+03f, -2.24514771e+03f, 1.29790024e+02f,
        4.49321826e+03f, -9.74844116e+02f, 9.66340393e+02f, -3.88899780e+03f,
        -2.00103931e+03f, -7.72032031e+03f, -6.76641064e+03f, -3.31634473e+03f,
        -9.96952148e+03f, 3.11959570e+03f, 1.31138563e+01f, -1.82725601e+01f,
        -3.67109656e+00f, -4.60897732e+00f, 8.63121319e+00f, -5.34481955e+00f,
        5.18420744e+00f, -4.64742756e+00f, -1.13651741e+00f, -6.10247517e+00f,
        -3.37333965e+00f, -2.99839497e+00f, -2.83469677e+00f, 2.97904253e+00f
    }
};

/*
 * MT: transpose of the Kalman current-estimator (filter) gain M (design.json
 * active.observer.M, 2n x p), p x 2n, row-major (row i is column i of M);
 * xh = xp + M (y - y_offset - C xp - D u_prev).
 */
FQ_PAPER_THERMAL_20_F_DATA_SECTION static const fq_paper_thermal_20_f_real fq_paper_thermal_20_f_MT[FQ_PAPER_THERMAL_20_F_NY][FQ_PAPER_THERMAL_20_F_NX] = {
    {
        2.36165196e-01f, 1.48313448e-01f, 1.16308331e-01f, 3.27667780e-02f,
        3.68397795e-02f, 6.25408888e-02f, 5.23415841e-02f, -7.23711997e-02f,
        -3.04892138e-02f, -3.84551212e-02f, 7.12643042e-02f, -2.63096881e-03f,
        4.60548066e-02f, 2.43998505e-02f, 1.25654846e+02f, 2.91351410e+02f,
        -7.76410446e+01f, -1.90041901e+02f, 2.21058456e+02f, -1.99506439e+02f,
        -1.74218918e+02f, 1.37224670e+02f, 7.03920412e+00f, 1.39415039e+02f,
        -4.66536980e+01f, -1.09299202e+02f, -1.02580957e+01f, -1.03586283e+01f
    },
    {
        1.88217744e-01f, -1.25722095e-01f, 2.48908792e-02f, -2.33461615e-03f,
        -8.95753969e-03f, 3.11763934e-03f, 1.13804163e-02f, 3.47235873e-02f,
        1.00348117e-02f, 1.24670297e-03f, -2.85362564e-02f, 1.40371006e-02f,
        -1.06505621e-02f, 2.30556950e-02f, 1.89744705e+02f, -6.35905991e+01f,
        -1.04947601e+02f, 1.60322861e+02f, 1.06065422e+02f, 5.97618217e+01f,
        1.07243179e+02f, 1.20224667e+01f, -1.56211044e+02f, 1.25542793e+02f,
        3.28748970e+01f, -1.50202179e+02f, -1.10597198e+02f, -9.93700409e+01f
    }
};

/*
 * KM: K M (the LQR gain times the estimator gain, computed in double from the stored
 * K and M), m x p, row-major; the output's command u = sat(up - KM r) = sat(-K xh).
 */
FQ_PAPER_THERMAL_20_F_DATA_SECTION static const fq_paper_thermal_20_f_real fq_paper_thermal_20_f_KM[FQ_PAPER_THERMAL_20_F_NU][FQ_PAPER_THERMAL_20_F_NY] = {
    {
        -2.48865631e+02f, 4.56779724e+02f
    },
    {
        -2.75931226e+03f, 4.13881885e+03f
    }
};

/*
 * y_offset: sensor readings at the linearisation point (design.json
 * active.observer.y_offset, zeros when absent), p; subtracted from every reading.
 */
FQ_PAPER_THERMAL_20_F_DATA_SECTION static const fq_paper_thermal_20_f_real fq_paper_thermal_20_f_y_offset[FQ_PAPER_THERMAL_20_F_NY] = {
    -2.95544276e-04f, -1.40715580e-04f
};

/*
 * y_range: full-scale range of each sensor (design.json active.observer.sensors[i].range);
 * a reading is valid when finite and within +-y_range.
 */
FQ_PAPER_THERMAL_20_F_DATA_SECTION static const fq_paper_thermal_20_f_real fq_paper_thermal_20_f_y_range[FQ_PAPER_THERMAL_20_F_NY] = {
    9.99999978e-03f, 9.99999978e-03f
};

/*
 * V_max: full-scale patch voltage, volts per unit command (design.json active.V_max), m.
 */
FQ_PAPER_THERMAL_20_F_DATA_SECTION static const fq_paper_thermal_20_f_real fq_paper_thermal_20_f_V_max[FQ_PAPER_THERMAL_20_F_NU] = {
    2.50000000e+02f, 2.50000000e+02f
};

/* u_max: command limit, |u| <= u_max (design.json active.u_max). */
static const fq_paper_thermal_20_f_real fq_paper_thermal_20_f_u_max = 1.00000000e+00f;

FQ_PAPER_THERMAL_20_F_CODE_SECTION void fq_paper_thermal_20_f_init(fq_paper_thermal_20_f_state *s)
{
    fq_paper_thermal_20_f_reset(s);
}

/* zero estimate and held command, so yp = C 0 + D 0 = 0 and up = -K 0 = 0 (the faults and counters are kept) */
static void fq_paper_thermal_20_f_zero_estimate(fq_paper_thermal_20_f_state *s)
{
    uint32_t j;
    for (j = 0u; j < (FQ_PAPER_THERMAL_20_F_NX + FQ_PAPER_THERMAL_20_F_NU); j++) {
        s->z[j] = 0.00000000e+00f;
    }
    for (j = 0u; j < FQ_PAPER_THERMAL_20_F_NX; j++) {
        s->xp[j] = 0.00000000e+00f;
    }
    for (j = 0u; j < FQ_PAPER_THERMAL_20_F_NU; j++) {
        s->u_prev[j] = 0.00000000e+00f;
        s->up[j] = 0.00000000e+00f;
    }
    for (j = 0u; j < FQ_PAPER_THERMAL_20_F_NY; j++) {
        s->yp[j] = 0.00000000e+00f;
        s->r[j] = 0.00000000e+00f;
    }
}

FQ_PAPER_THERMAL_20_F_CODE_SECTION void fq_paper_thermal_20_f_reset(fq_paper_thermal_20_f_state *s)
{
    uint32_t i;
    fq_paper_thermal_20_f_zero_estimate(s);
    for (i = 0u; i < FQ_PAPER_THERMAL_20_F_NY; i++) {
        s->run[i] = 0u;
    }
    s->fault = 0u;
    s->latched = 0u;
    s->n_invalid = 0u;
}

/* validity of the readings: .invalid, the run counters and the sensor fault bits */
static unsigned int fq_paper_thermal_20_f_check_inputs(fq_paper_thermal_20_f_state *s, const fq_paper_thermal_20_f_inputs *in, fq_paper_thermal_20_f_outputs *out)
{
    unsigned int invalid = 0u;
    unsigned int w = 0u;
    uint32_t i;
    for (i = 0u; i < FQ_PAPER_THERMAL_20_F_NY; i++) {
        if (fq_inrange_f(in->y[i], fq_paper_thermal_20_f_y_range[i]) == 0u) {
            invalid |= (1u << i);
            if (s->run[i] < FQ_PAPER_THERMAL_20_F_FAULT_AFTER) {
                s->run[i]++;
            }
            if (s->n_invalid < UINT32_MAX) {
                s->n_invalid++;
            }
        } else {
            s->run[i] = 0u;
        }
        if (s->run[i] >= FQ_PAPER_THERMAL_20_F_FAULT_AFTER) {
            w |= (1u << i);
        }
    }
    out->invalid = (uint_least16_t)invalid;
    out->n_invalid = s->n_invalid;
    return w;
}

FQ_PAPER_THERMAL_20_F_RAMFUNC void fq_paper_thermal_20_f_output(fq_paper_thermal_20_f_state *s, const fq_paper_thermal_20_f_inputs *in, fq_paper_thermal_20_f_outputs *out)
{
    unsigned int w = fq_paper_thermal_20_f_check_inputs(s, in, out);
    unsigned int finite = 1u;
    uint32_t i;
    fq_paper_thermal_20_f_real *z = s->z;           /* [xh; u]: the command here, the corrected estimate in the update */

    if ((w == 0u) && (out->invalid == 0u)) {
        /* innovation: r = (y - y_offset) - yp, yp = C xp + D u_prev precomputed by the update */
        for (i = 0u; i < FQ_PAPER_THERMAL_20_F_NY; i++) {
            s->r[i] = (in->y[i] - fq_paper_thermal_20_f_y_offset[i]) - s->yp[i];
        }
    } else {
        /* the sample is dropped: r = 0, a prediction-only step */
        for (i = 0u; i < FQ_PAPER_THERMAL_20_F_NY; i++) {
            s->r[i] = 0.00000000e+00f;
        }
    }
    /* command: u = sat(up - KM r) = sat(-K (xp + M r)), up = -K xp precomputed by the update
       (r = 0: u = sat(up) exactly); a non-finite v fails both comparisons of fq_inrange */
    for (i = 0u; i < FQ_PAPER_THERMAL_20_F_NU; i++) {
        const fq_paper_thermal_20_f_real v = s->up[i] - fq_dot_f(fq_paper_thermal_20_f_KM[i], s->r, FQ_PAPER_THERMAL_20_F_NY);
        if (fq_isfinite_f(v) == 0u) {
            finite = 0u;
        } else if (fq_inrange_f(v, fq_paper_thermal_20_f_u_max) == 0u) {
            w |= FQ_PAPER_THERMAL_20_F_STATUS_CMD_SAT;
        } else {
            /* inside the limit */
        }
        z[FQ_PAPER_THERMAL_20_F_NX + i] = fq_sat_f(v, fq_paper_thermal_20_f_u_max);
    }
    if (finite == 0u) {
        w |= FQ_PAPER_THERMAL_20_F_FAULT_NONFINITE;
    }
    if ((w & FQ_PAPER_THERMAL_20_F_FAULT_HALT) != 0u) {
        /* fault: zero command, zero estimate (restarts from zero when the fault clears) */
        fq_paper_thermal_20_f_zero_estimate(s);
    }
    for (i = 0u; i < FQ_PAPER_THERMAL_20_F_NU; i++) {
        out->u[i] = z[FQ_PAPER_THERMAL_20_F_NX + i];
        out->volts[i] = z[FQ_PAPER_THERMAL_20_F_NX + i] * fq_paper_thermal_20_f_V_max[i];
    }
    s->fault = (uint_least16_t)w;
    s->latched = (uint_least16_t)(s->latched | (w & FQ_PAPER_THERMAL_20_F_FAULT_MASK));
    out->fault = s->fault;
}

FQ_PAPER_THERMAL_20_F_RAMFUNC void fq_paper_thermal_20_f_update(fq_paper_thermal_20_f_state *s, const fq_paper_thermal_20_f_inputs *in, fq_paper_thermal_20_f_outputs *out)
{
    (void)in;
    if ((s->fault & FQ_PAPER_THERMAL_20_F_FAULT_HALT) == 0u) {
        unsigned int finite = 1u;
        uint32_t i;
        uint32_t j;
        fq_paper_thermal_20_f_real *z = s->z;       /* [xh; u] */
        /* correct: xh = xp + M r (M^T row by row; r = 0 for a dropped sample) */
        for (j = 0u; j < FQ_PAPER_THERMAL_20_F_NX; j++) {
            z[j] = s->xp[j];
        }
        for (i = 0u; i < FQ_PAPER_THERMAL_20_F_NY; i++) {
            const fq_paper_thermal_20_f_real ri = s->r[i];
            for (j = 0u; j < FQ_PAPER_THERMAL_20_F_NX; j++) {
                z[j] += fq_paper_thermal_20_f_MT[i][j] * ri;
            }
        }
        /* predict: xp = A xh + B u = [A B] [xh; u]; the command is held for D */
        for (j = 0u; j < FQ_PAPER_THERMAL_20_F_NX; j++) {
            s->xp[j] = fq_dot_f(fq_paper_thermal_20_f_AB[j], s->z, FQ_PAPER_THERMAL_20_F_NX + FQ_PAPER_THERMAL_20_F_NU);
            finite &= fq_isfinite_f(s->xp[j]);
        }
        for (j = 0u; j < FQ_PAPER_THERMAL_20_F_NU; j++) {
            s->u_prev[j] = z[FQ_PAPER_THERMAL_20_F_NX + j];
        }
        /* precompute for the next output: yp = C xp + D u (the command just held), up = -K xp */
        for (i = 0u; i < FQ_PAPER_THERMAL_20_F_NY; i++) {
            s->yp[i] = fq_dot_f(fq_paper_thermal_20_f_C[i], s->xp, 14u);
            finite &= fq_isfinite_f(s->yp[i]);
        }
        for (i = 0u; i < FQ_PAPER_THERMAL_20_F_NU; i++) {
            s->up[i] = -fq_dot_f(fq_paper_thermal_20_f_K[i], s->xp, FQ_PAPER_THERMAL_20_F_NX);
            finite &= fq_isfinite_f(s->up[i]);
        }
        if (finite == 0u) {
            /* the command already went out; the next sample starts from a zero estimate */
            fq_paper_thermal_20_f_zero_estimate(s);
            s->fault = (uint_least16_t)(s->fault | FQ_PAPER_THERMAL_20_F_FAULT_NONFINITE);
            s->latched = (uint_least16_t)(s->latched | FQ_PAPER_THERMAL_20_F_FAULT_NONFINITE);
            out->fault = s->fault;
        }
    }
}

FQ_PAPER_THERMAL_20_F_RAMFUNC void fq_paper_thermal_20_f_step(fq_paper_thermal_20_f_state *s, const fq_paper_thermal_20_f_inputs *in, fq_paper_thermal_20_f_outputs *out)
{
    fq_paper_thermal_20_f_output(s, in, out);
    fq_paper_thermal_20_f_update(s, in, out);
}
