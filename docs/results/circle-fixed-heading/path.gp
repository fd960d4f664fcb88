set terminal pngcairo size 1000,760 font 'Sans,11'
set grid
set output 'docs/results/circle-fixed-heading/path.png'
set title 'Circle: path and camera axes'
set xlabel 'x_W [m]'
set ylabel 'y_W [m]'
set size ratio -1
set arrow from 6,-1 to 6,1 nohead lw 4 lc rgb 'black'
plot 'docs/results/circle-fixed-heading/track.dat' u 12:13 w l dt 2 t 'reference', '' u 2:3 w l lw 2 t 'flown', 'docs/results/circle-fixed-heading/axes.dat' u 1:2:3:4 w vectors lc rgb 'blue' t 'z_c'
