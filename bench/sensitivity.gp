# bench/sensitivity.gp -- docs/sensitivity.png: the sticking fraction of each variant with its
# 95 % Wilson interval (bench/sensitivity.sh passes datafile and outfile).
set terminal pngcairo size 900,500 font ",11"
set output outfile
set title "Sticking fraction at R_{agg}/r_1 = 10, {/Symbol f} = 0.5, 5 m/s (ice, head-on CPE), 95 % Wilson intervals"
set ylabel "P(stick)"
set yrange [0:1]
set xrange [-0.5:*]
set offsets 0, 0.5, 0, 0
set grid ytics
set key off
stats datafile using 1 nooutput
set xrange [-0.5:STATS_max + 0.5]
# the default's interval as a band across the plot
stats datafile every ::0::0 using 4 name "DLO" nooutput
stats datafile every ::0::0 using 5 name "DHI" nooutput
set object 1 rect from graph 0, first DLO_min to graph 1, first DHI_max fc rgb "#dde8f5" fs solid 0.6 behind
set arrow 1 from graph 0, first 0.5 to graph 1, first 0.5 nohead dt 2 lc rgb "gray40"
plot datafile using 1:3:4:5:xtic(2) with yerrorbars pt 7 ps 1.5 lw 2 lc rgb "#1f4e9a"
