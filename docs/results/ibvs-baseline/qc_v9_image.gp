set terminal pngcairo size 1000,760 font 'Sans,11'
set grid
set output 'docs/results/ibvs-baseline/qc_v9_image.png'
set title 'Quarter circle at 9 m/s: true feature track in the real image'
set xlabel 's_x [-] (normalised image coordinate)'
set ylabel 's_y [-] (down)'
set xrange [-1.3:1.3]
set yrange [1.0:-1.0]
set object 1 rect from -1.19,-0.89 to 1.19,0.89 fs empty border lc rgb 'black'
plot 'docs/results/ibvs-baseline/track_qc_v9_pcvpc.dat' u 5:6 w l lw 2 lc rgb 'blue' t 'PCVPC', 'docs/results/ibvs-baseline/track_qc_v9_ibvs.dat' u 5:6 w l lw 2 lc rgb 'red' t 'IBVS'
