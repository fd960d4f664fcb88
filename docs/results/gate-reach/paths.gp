set terminal pngcairo size 1000,760 font 'Sans,11'
set grid
set output 'docs/results/gate-reach/paths.png'
set title 'Gate reaching: paths (top view)'
set xlabel 'x_W [m]'
set ylabel 'y_W [m]'
set size ratio -1
set arrow from 6,-1 to 6,1 nohead lw 4 lc rgb 'black'
plot 'docs/results/gate-reach/track_start1.dat' u 2:3 w l lw 2 t 'start 1', 'docs/results/gate-reach/track_start2.dat' u 2:3 w l lw 2 t 'start 2', 'docs/results/gate-reach/track_start3.dat' u 2:3 w l lw 2 t 'start 3', 'docs/results/gate-reach/track_start4.dat' u 2:3 w l lw 2 t 'start 4', 'docs/results/gate-reach/track_start5.dat' u 2:3 w l lw 2 t 'start 5', '-' u 1:2 w p pt 7 ps 2 lc rgb 'red' t 'goal'
3.900000 0.000000
e
