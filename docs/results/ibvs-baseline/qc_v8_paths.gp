set terminal pngcairo size 1000,760 font 'Sans,11'
set grid
set output 'docs/results/ibvs-baseline/qc_v8_paths.png'
set title 'Quarter circle at 8 m/s: PCVPC (ok) vs IBVS (failed), top view'
set xlabel 'x_W [m]'
set ylabel 'y_W [m]'
set size ratio -1
set arrow from 6,-1 to 6,1 nohead lw 4 lc rgb 'black'
plot 'docs/results/ibvs-baseline/track_qc_v8_pcvpc.dat' u 9:10 w l dt 3 lw 1.5 lc rgb 'gray40' t 'reference', 'docs/results/ibvs-baseline/track_qc_v8_pcvpc.dat' u 2:3 w l lw 2 lc rgb 'blue' t 'PCVPC', 'docs/results/ibvs-baseline/track_qc_v8_ibvs.dat' u 2:3 w l lw 2 lc rgb 'red' t 'IBVS'
