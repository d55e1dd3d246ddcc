# placeholder until sources land
