<fcd-export/>
