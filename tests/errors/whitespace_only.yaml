
   
# nothing here
