set terminal pngcairo size 1000,760 font 'Sans,11'
set grid
set output 'docs/results/ibvs-baseline/qc_v2_altitude.png'
set title 'Quarter circle at 2 m/s: altitude'
set xlabel 'time [s]'
set ylabel 'z_W [m]'
plot 'docs/results/ibvs-baseline/track_qc_v2_pcvpc.dat' u 1:4 w l lw 2 lc rgb 'blue' t 'PCVPC', 'docs/results/ibvs-baseline/track_qc_v2_ibvs.dat' u 1:4 w l lw 2 lc rgb 'red' t 'IBVS'
