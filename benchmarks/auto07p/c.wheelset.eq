# centred-run equilibrium branch U = 0 in V = PAR(1) from 100 km/h up: locate the Hopf point (HB)
NDIM=4, IPS=1, IRS=0, ILP=0
ICP=[1]
NTST=50, NCOL=4, IAD=3, ISP=2, ISW=1, IPLT=0, NBC=0, NINT=0
NMX=200, NPR=1000, MXBF=0, IID=0, ITMX=8, ITNW=7, NWTN=3, JAC=1
EPSL=1e-10, EPSU=1e-10, EPSS=1e-8
DS=0.5, DSMIN=1e-5, DSMAX=2.0, IADS=1
UZSTOP={1: 72.3}
STOP=['HB1']
