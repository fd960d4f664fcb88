set terminal pngcairo size 1000,760 font 'Sans,11'
set grid
set output 'docs/results/quarter-circle/path_v1.png'
set title 'Quarter circle at 1 m/s: path and camera axes (blue z_c, red x_c)'
set xlabel 'x_W [m]'
set ylabel 'y_W [m]'
set size ratio -1
set xrange [-3:7]
set yrange [-7:7]
set arrow from 6,-1 to 6,1 nohead lw 4 lc rgb 'black'
plot 'docs/results/quarter-circle/track_v1.dat' u 12:13 w l dt 2 lc rgb 'gray40' t 'reference', 'docs/results/quarter-circle/track_v1.dat' u 2:3 w l lw 2 lc rgb 'black' t 'flown', 'docs/results/quarter-circle/axes_v1.dat' u 1:2:3:4 w vectors lc rgb 'blue' t 'z_c', '' u 1:2:5:6 w vectors lc rgb 'red' t 'x_c'
