set terminal pngcairo size 1000,760 font 'Sans,11'
set grid
set output 'docs/results/circle-fixed-heading/image.png'
set title 'Feature track in the image'
set xlabel 's_x [-]'
set ylabel 's_y [-] (down)'
set xrange [-1.25:1.25]
set yrange [0.95:-0.95]
set object 1 rect from -1.19,-0.89 to 1.19,0.89 fs empty border lc rgb 'black'
set cblabel 'time [s]'
plot 'docs/results/circle-fixed-heading/track.dat' u 5:6:1 w p pt 7 ps 0.4 lc palette notitle
