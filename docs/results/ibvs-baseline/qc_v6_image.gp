set terminal pngcairo size 1000,760 font 'Sans,11'
set grid
set output 'docs/results/ibvs-baseline/qc_v6_image.png'
set title 'Quarter circle at 6 m/s: true feature track in the real image'
set xlabel 's_x = x/z [-]'
set ylabel 's_y = y/z [-] (down)'
set xrange [-1.311:1.311]
set yrange [0.9832:-0.9832]
set object 1 rect from -1.192,-0.8939 to 1.192,0.8939 fs empty border lc rgb 'black'
set object 2 rect from -0.9,-0.5 to 0.9,0.5 fs empty border lc rgb 'red' dt 2
plot 'docs/results/ibvs-baseline/track_qc_v6_pcvpc.dat' u 5:6 w l lw 2 lc rgb 'blue' t 'PCVPC', 'docs/results/ibvs-baseline/track_qc_v6_ibvs.dat' u 5:6 w l lw 2 lc rgb 'red' t 'IBVS'
